#pragma once
// How a session's analysis leaves the program: one JSON object (`analyse --json`, the closing
// `{"event":"analysis"}` line of `run --json`, and the stored result_json), and the text report in
// the paper's layout with the paper's own figures beside ours.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "analysis/session_analysis.h"

namespace sb::app {

// The version of the JSON layout below; stored beside every result (analysis_runs.result_schema).
inline constexpr int kAnalysisJsonSchema = 1;

nlohmann::json analysisOptionsJson(const analysis::SessionAnalysisOptions& options,
                                   const std::string& modelSource);

// The session's analysis as one object (docs/analysis-session.md lists every key). Absent parts are
// absent, never zero; what could not be computed is listed in "not_computed".
nlohmann::json sessionAnalysisJson(std::int64_t session, const analysis::SessionAnalysis& result);

// The report as text: section 4 (random error, centre S-curves, Table 2, drift) and section 5
// (calibration before and after), each figure beside the paper's where the paper gives one.
std::string sessionAnalysisText(std::int64_t session, const analysis::SessionAnalysis& result);

Result<analysis::TruthMethod> parseMethod(const std::string& method);

}  // namespace sb::app
