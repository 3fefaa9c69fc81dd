#pragma once
// The glue of the per-session analysis for `run`, `resume`, `analyse` and `model export`: the
// command-line options, a stored session read into records (acquisition labels them from the
// stored campaign), the pure analysis (analysis::analyseSession), and the run stored with its
// options, the program version and every per-position figure (db::Store::addAnalysisRun).

#include <CLI/CLI.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "analysis/session_analysis.h"
#include "db/model_file.h"
#include "db/store.h"

namespace sb::app {

struct AnalysisCliOptions {
  std::string method = "optics";  // optics | linear | joint
  int harmonics = 0;              // 0: sine only
  int folds = 2;
  bool driftCorrected = false;
  bool fitK2 = false;
  std::string modelPath;  // --model: compensate with this model file
  bool force = false;     // --force: accept a model made for another sensor
};

void addAnalysisOptions(CLI::App& command, AnalysisCliOptions& options, bool withModel);

// The options a stored run's options_json names, when they are the command line's (a run made with
// a --model file gives nullopt: the file may be gone); checked by giving the same JSON back.
std::optional<AnalysisCliOptions> cliOptionsOfStoredRun(const nlohmann::json& optionsJson);

struct SessionAnalysisRun {
  db::SessionId session = 0;
  analysis::SessionAnalysisOptions options;
  std::string modelSource;  // the --model file, or empty
  std::optional<db::CompensationModelFile> givenModel;
  analysis::SessionAnalysis result;
  std::vector<std::string> notes;  // what the stored session could not be read as usual with (stderr)
};

// What the analysis keeps of each scan's per-position points: all of them (what `report` shows, the
// store keeps and a model export reads for the angles its scans covered), or none (a printed
// analysis: its memory then does not grow with the session's scan positions).
enum class ScanPoints { Kept, Dropped };

// Reads the session (its stored bench, campaign and samples) one sequence at a time, checks a
// --model against the session's sensor, and analyses each sequence as it comes
// (analysis::SessionAnalyser). Errors name the session or the file.
Result<SessionAnalysisRun> analyseStoredSession(const db::SessionReader& store, db::SessionId session,
                                                const AnalysisCliOptions& cli,
                                                ScanPoints points = ScanPoints::Kept);

// The run as the store keeps it (one analysis_runs row and its points, not yet stored): what
// storeAnalysisRun writes, and what `report` shows of a session that has no stored run.
struct AnalysisRunRows {
  db::AnalysisRunRecord record;
  std::vector<db::ScurvePointRow> scurve;
  std::vector<db::GridPointRow> grid;
};
Result<AnalysisRunRows> analysisRunRows(const db::SessionReader& store, const SessionAnalysisRun& run);

// The run into analysis_runs with its per-position points; returns the run's id.
Result<std::int64_t> storeAnalysisRun(db::Store& store, const SessionAnalysisRun& run);

}  // namespace sb::app
