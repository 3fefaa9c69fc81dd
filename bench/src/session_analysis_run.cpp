#include "session_analysis_run.h"

#include <fmt/core.h>

#include <map>
#include <optional>
#include <vector>

#include "acquisition/session_records.h"
#include "devices/sim/sensor_photometry.h"
#include "session_analysis_output.h"
#include "wiring.h"

namespace sb::app {

void addAnalysisOptions(CLI::App& command, AnalysisCliOptions& options, bool withModel) {
  command.add_option("--method", options.method, "truth of the S-curve: optics | linear | joint")
      ->capture_default_str();
  command
      .add_option("--harmonics", options.harmonics, "also fit K harmonics and compensate with them (0: sine)")
      ->check(CLI::Range(0, analysis::kMaxHarmonics))
      ->capture_default_str();
  command.add_option("--folds", options.folds, "folds of the out-of-sample check of each fit")
      ->check(CLI::Range(2, 20))
      ->capture_default_str();
  command.add_flag("--drift-corrected", options.driftCorrected,
                   "subtract the reference position's drift (from its revisits) before the fits");
  command.add_flag("--k2", options.fitK2, "also fit the radial distortion's k2 in the calibration");
  if (withModel) {
    command.add_option(
        "--model", options.modelPath,
        "compensate with this model file (starbench model export) instead of the session's centre scans");
    command.add_flag("--force", options.force, "use a --model made for another sensor");
  }
}

namespace {

Result<analysis::SessionAnalysisOptions> analysisOptions(const AnalysisCliOptions& cli) {
  auto method = parseMethod(cli.method);
  if (!method) return tl::unexpected(method.error());
  analysis::SessionAnalysisOptions options;
  options.method = *method;
  options.harmonics = cli.harmonics;
  options.folds = cli.folds;
  options.driftCorrected = cli.driftCorrected;
  options.calibration.fitK2 = cli.fitK2;
  if (auto ok = options.validate(); !ok) return tl::unexpected(ok.error());
  return options;
}

// A session measured on a replay bench (kind = "replay", by `run`) holds the recorded session's
// data: its optics truth, sensor model and photometry are the recorded session's stored bench,
// followed through a replay of a replay. When that session cannot be read any more, the replay
// bench itself is used, and a note says what is missing.
acq::BenchConfig recordedBench(acq::BenchConfig bench, std::vector<std::string>& notes) {
  constexpr int kMaxDepth = 8;  // a replay of a replay of ...: no real chain is longer
  for (int depth = 0; depth < kMaxDepth && bench.replayed(); ++depth) {
    const std::string file = bench.sensor.link.replayStore;
    const db::SessionId id = bench.sensor.link.replaySession;
    auto source = db::Store::openReadOnly(file);
    auto record = source ? source->session(id) : Result<db::SessionRecord>(tl::unexpected(source.error()));
    auto recorded =
        record ? storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion)
               : Result<acq::BenchConfig>(tl::unexpected(record.error()));
    if (!recorded) {
      notes.push_back(fmt::format(
          "the session was measured on a replay of session {} in {}, which cannot be read ({}): analysed "
          "as measured on the replay bench, without the recorded sensor's optics truth",
          id, file, recorded.error().message));
      return bench;
    }
    notes.push_back(
        fmt::format("measured on a replay of session {} (UUID {}) in {}: analysed with that "
                    "session's stored bench",
                    id, record->uuid.empty() ? "none" : record->uuid, file));
    bench = std::move(*recorded);
  }
  return bench;
}

}  // namespace

std::optional<AnalysisCliOptions> cliOptionsOfStoredRun(const nlohmann::json& optionsJson) {
  if (!optionsJson.is_object() || optionsJson.contains("model")) return std::nullopt;
  AnalysisCliOptions cli;
  try {
    cli.method = optionsJson.at("method").get<std::string>();
    cli.harmonics = optionsJson.at("harmonics").get<int>();
    cli.folds = optionsJson.at("folds").get<int>();
    cli.driftCorrected = optionsJson.at("drift_corrected").get<bool>();
    cli.fitK2 = optionsJson.at("fit_k2").get<bool>();
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
  auto options = analysisOptions(cli);
  if (!options || analysisOptionsJson(*options, {}) != optionsJson) return std::nullopt;
  return cli;
}

Result<SessionAnalysisRun> analyseStoredSession(const db::SessionReader& store, db::SessionId session,
                                                const AnalysisCliOptions& cli, ScanPoints points) {
  SessionAnalysisRun run;
  run.session = session;
  auto options = analysisOptions(cli);
  if (!options) return tl::unexpected(options.error());
  run.options = std::move(*options);
  auto record = store.session(session);
  if (!record) return tl::unexpected(record.error());
  if (!cli.modelPath.empty()) {
    // A model that cannot be read is the user's to fix: a usage error, naming the file.
    auto model = db::readModelFile(cli.modelPath);
    if (!model) return fail(Errc::Config, "--model: " + model.error().message);
    if (auto applies = db::checkModelApplies(*model, record->info.sensor.model, record->info.sensor.serial);
        !applies && !cli.force) {
      return fail(Errc::Config, applies.error().message + " (--force uses it anyway)");
    }
    run.options.givenModel = db::scurveModels(*model);
    run.modelSource = cli.modelPath;
    run.givenModel = std::move(*model);
  }
  auto bench = storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion);
  if (!bench) return tl::unexpected(bench.error());
  std::vector<std::string> benchNotes;
  if (bench->replayed()) bench = recordedBench(std::move(*bench), benchNotes);
  // One sequence read and analysed at a time: what is held is the largest sequence and the
  // per-sequence results (analysis::SessionAnalyser), with the points only when they are kept.
  std::optional<analysis::SessionAnalyser> analyser;
  analysis::SessionAnalyser::ScanSink sink;
  if (points == ScanPoints::Dropped) sink = [](const analysis::ScurveScanResult&) -> Status { return {}; };
  auto streamed = acq::streamStoredSessionRecords(
      store, session, *bench, devices::sim::onAxisPhotometry,
      acq::SessionStreamOptions{.referenceRevisits = run.options.driftCorrected},
      [&](acq::StoredSessionFacts&& facts) -> Status {
        auto created = analysis::SessionAnalyser::create(std::move(facts.records), run.options,
                                                         std::move(facts.referenceRevisits), sink);
        if (!created) return tl::unexpected(created.error());
        analyser.emplace(std::move(*created));
        return {};
      },
      [&](analysis::SequenceRecord&& sequence, db::SequenceId) -> Status { return analyser->add(sequence); });
  if (!streamed) return tl::unexpected(streamed.error());
  run.notes = std::move(benchNotes);
  for (auto& note : streamed->notes) run.notes.push_back(std::move(note));
  auto result = analyser->finish();
  if (!result) return tl::unexpected(result.error());
  run.result = std::move(*result);
  return run;
}

Result<AnalysisRunRows> analysisRunRows(const db::SessionReader& store, const SessionAnalysisRun& run) {
  auto sequences = store.sequences(run.session);
  if (!sequences) return tl::unexpected(sequences.error());
  std::map<std::int64_t, db::SequenceId> ids;
  for (const auto& s : *sequences) ids[s.sequence.info.ordinal] = s.sequence.id;
  auto idOf = [&](std::int64_t ordinal) -> Result<db::SequenceId> {
    if (auto it = ids.find(ordinal); it != ids.end()) return it->second;
    return fail(Errc::Storage, fmt::format("session {} has no stored sequence {}", run.session, ordinal));
  };

  AnalysisRunRows rows;
  std::vector<db::ScurvePointRow>& scurvePoints = rows.scurve;
  for (const auto& s : run.result.scurves) {
    auto id = idOf(s.ordinal);
    if (!id) return tl::unexpected(id.error());
    for (const auto& p : s.points) {
      db::ScurvePointRow row;
      row.sequenceId = *id;
      row.positionOrdinal = p.ordinal;
      row.commandedDeg = p.commandedDeg;
      row.truePx = p.truePx;
      row.trueSubPixel = p.trueSubPixel;
      row.measuredPx = p.measuredPx;
      row.errorPx = p.errorPx;
      row.fittedPx = p.fittedPx;
      row.compensatedErrorPx = p.compensatedErrorPx;
      row.compensatedGivenModelErrorPx = p.compensatedGivenModelErrorPx;
      scurvePoints.push_back(row);
    }
  }
  std::vector<db::GridPointRow>& gridPoints = rows.grid;
  if (const auto& c = run.result.calibration) {
    auto id = idOf(c->ordinal);
    if (!id) return tl::unexpected(id.error());
    const auto& before = c->result.before;
    for (std::size_t i = 0; i < c->positions.size(); ++i) {
      const auto& position = c->positions[i];
      db::GridPointRow row;
      row.sequenceId = *id;
      row.positionOrdinal = position.ordinal;
      row.outerDeg = position.outerDeg;
      row.innerDeg = position.innerDeg;
      if (i < before.calibration.residuals.size() && before.calibration.residuals[i].present) {
        row.residualXPx = before.calibration.residuals[i].dxPx;
        row.residualYPx = before.calibration.residuals[i].dyPx;
      }
      if (before.accuracy && i < before.accuracy->perPosition.size() && before.accuracy->present[i]) {
        row.accuracyXArcsec = before.accuracy->perPosition[i].xArcsec;
        row.accuracyYArcsec = before.accuracy->perPosition[i].yArcsec;
      }
      if (const auto& after = c->result.after) {
        if (i < after->calibration.residuals.size() && after->calibration.residuals[i].present) {
          row.residualAfterXPx = after->calibration.residuals[i].dxPx;
          row.residualAfterYPx = after->calibration.residuals[i].dyPx;
        }
        if (after->accuracy && i < after->accuracy->perPosition.size() && after->accuracy->present[i]) {
          row.accuracyAfterXArcsec = after->accuracy->perPosition[i].xArcsec;
          row.accuracyAfterYArcsec = after->accuracy->perPosition[i].yArcsec;
        }
      }
      gridPoints.push_back(row);
    }
  }
  db::AnalysisRunRecord& record = rows.record;
  record.softwareVersion = std::string("starbench ") + STARBENCH_VERSION;
  record.optionsJson = analysisOptionsJson(run.options, run.modelSource).dump();
  record.resultJson = sessionAnalysisJson(run.session, run.result).dump();
  record.resultSchema = kAnalysisJsonSchema;
  record.modelSource = run.modelSource;
  return rows;
}

Result<std::int64_t> storeAnalysisRun(db::Store& store, const SessionAnalysisRun& run) {
  auto rows = analysisRunRows(store, run);
  if (!rows) return tl::unexpected(rows.error());
  return store.addAnalysisRun(run.session, rows->record, rows->scurve, rows->grid);
}

}  // namespace sb::app
