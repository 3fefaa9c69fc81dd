// `starbench run`, `resume` and `analyse`: a campaign from its files to stored samples and the
// S-curve / random-error analysis. The analysis always reads the session back from the store
// (db::replay), for a live run as for `analyse`, so both print the same numbers by construction.

#include <fmt/core.h>

#include <cstdio>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "acquisition/campaign_config.h"
#include "acquisition/motion_limits.h"
#include "acquisition/plan.h"
#include "acquisition/runner.h"
#include "analysis/compensation.h"
#include "analysis/scurve.h"
#include "analysis/statistics.h"
#include "commands.h"
#include "db/replay.h"
#include "db/store.h"
#include "progress_render.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

struct AnalysisOptions {
  std::string method = "optics";  // optics | linear | joint
  int harmonics = 0;              // 0: sine only
};

struct SequenceAnalysis {
  std::int64_t ordinal = 0;
  std::optional<db::SequenceId> sequenceId;
  std::string name;
  std::string kind;  // the analysis tag (acq::analysis_tag): "scurve", "random_error", "none"
  nlohmann::json result;
  std::string error;  // non-empty: this sequence could not be analysed (why)
};

Result<analysis::TruthMethod> parseMethod(const std::string& method) {
  if (method == "optics") return analysis::TruthMethod::Optics;
  if (method == "linear") return analysis::TruthMethod::LinearFit;
  if (method == "joint") return analysis::TruthMethod::LinearJointFit;
  return fail(Errc::InvalidArgument,
              fmt::format("--method must be optics, linear or joint; got '{}'", method));
}

// Ordinals of the measurement positions of each planned sequence (reference revisits left out).
std::map<std::int64_t, std::set<std::int64_t>> measurementOrdinals(const acq::Plan& plan) {
  std::map<std::int64_t, std::set<std::int64_t>> out;
  for (const auto& seq : plan.sequences) {
    auto& ordinals = out[seq.index];
    for (const auto& p : seq.positions) {
      if (p.role == acq::PositionRole::Measurement) ordinals.insert(p.ordinal);
    }
  }
  return out;
}

Result<nlohmann::json> analyseScurve(const db::ReplaySequence& seq,
                                     const std::vector<const db::ReplayPoint*>& points,
                                     const analysis::BenchGeometry& geometry,
                                     const AnalysisOptions& options) {
  const bool outer = seq.scannedAxis == "outer";
  const auto axis = outer ? analysis::ScanAxis::Outer : analysis::ScanAxis::Inner;
  std::vector<analysis::ScanPosition> scan;
  scan.reserve(points.size());
  for (const auto* p : points) {
    analysis::ScanPosition s;
    s.commandedDeg = outer ? p->commandedOuterDeg : p->commandedInnerDeg;
    s.otherDeg = outer ? p->commandedInnerDeg : p->commandedOuterDeg;
    s.meanPx = outer ? p->stats.meanXPx : p->stats.meanYPx;
    s.stdPx = outer ? p->stats.stdXPx : p->stats.stdYPx;
    s.count = p->stats.count;
    scan.push_back(s);
  }
  auto method = parseMethod(options.method);
  if (!method) return tl::unexpected(method.error());
  Result<analysis::ScurveExtraction> extraction = fail(Errc::InvalidArgument, "no method");
  switch (*method) {
    case analysis::TruthMethod::Optics:
      extraction = analysis::extractScurveOptics(scan, axis, geometry);
      break;
    case analysis::TruthMethod::LinearFit:
      extraction = analysis::extractScurveLinear(scan, axis);
      break;
    case analysis::TruthMethod::LinearJointFit:
      extraction = analysis::extractScurveLinearJoint(scan, axis, std::max(1, options.harmonics));
      break;
  }
  if (!extraction) return tl::unexpected(extraction.error());
  if (!extraction->usable)
    return fail(Errc::NotUsable, "S-curve extraction not usable: " + extraction->reason);
  analysis::ScurveFitOptions fitOptions;
  fitOptions.harmonics = options.harmonics;
  auto fit = analysis::fitScurve(*extraction, fitOptions);
  if (!fit) return tl::unexpected(fit.error());
  nlohmann::json j{
      {"axis", seq.scannedAxis},
      {"method", options.method},
      {"positions", scan.size()},
      {"scale_px_per_deg", extraction->scalePxPerDeg},
      {"span_px", extraction->spanPx},
      {"peak_to_peak_px", extraction->errorPeakToPeakPx},
      {"amplitude_px", fit->sine.model.amplitudePx},
      {"phase_rad", fit->sine.model.phaseRad},
      {"offset_px", fit->sine.model.offsetPx},
      {"amplitude_se_px", fit->sine.amplitudeSePx},
      {"phase_se_rad", fit->sine.phaseSeRad},
      {"fit_residual_std_px", fit->sine.quality.residualStdPx},
      {"fit_usable", fit->usable},
      {"fit_note", fit->note},
  };
  if (!fit->usable) j["fit_reason"] = fit->reason;
  if (fit->harmonic) j["harmonics"] = fit->harmonic->terms.size();
  auto report = analysis::compensateScurve(*extraction, fit->model());
  if (report) {
    j["std_before_px"] = report->stdBeforePx;
    j["std_after_px"] = report->stdAfterPx;
    j["improvement_percent"] = report->improvementPercent;
  } else {
    j["std_before_px"] = extraction->errorStdPx;
    j["compensation_error"] = report.error().message;
  }
  return j;
}

Result<nlohmann::json> analyseRandom(const std::vector<const db::ReplayPoint*>& points) {
  std::vector<double> stdX;
  std::vector<double> stdY;
  for (const auto* p : points) {
    if (p->stats.count < 2) continue;  // a std needs two readings
    stdX.push_back(p->stats.stdXPx);
    stdY.push_back(p->stats.stdYPx);
  }
  auto meanX = analysis::mean(stdX);
  auto meanY = analysis::mean(stdY);
  if (!meanX || !meanY) return fail(Errc::NotUsable, "no position with two or more samples");
  return nlohmann::json{{"positions", stdX.size()}, {"mean_std_x_px", *meanX}, {"mean_std_y_px", *meanY}};
}

// The analysis a stored sequence gets: its procedure's tag when the stored campaign still expands
// into a plan, else (a campaign this version no longer reads) what its scanned axis says.
std::string analysisTagOf(const db::ReplaySequence& seq, const std::map<std::int64_t, std::string>& tags) {
  if (auto it = tags.find(seq.ordinal); it != tags.end()) return it->second;
  const bool scan = seq.scannedAxis == "outer" || seq.scannedAxis == "inner";
  return std::string(scan ? acq::analysis_tag::kSCurve : acq::analysis_tag::kRandomError);
}

Result<std::vector<SequenceAnalysis>> analyseStored(const db::Store& store, db::SessionId session,
                                                    const AnalysisOptions& options) {
  auto record = store.session(session);
  if (!record) return tl::unexpected(record.error());
  auto bench = storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion);
  if (!bench) return tl::unexpected(bench.error());
  auto geometry = benchGeometry(*bench);
  if (!geometry) return tl::unexpected(geometry.error());
  std::map<std::int64_t, std::set<std::int64_t>> measurement;
  std::map<std::int64_t, std::string> analysisTags;  // sequence ordinal -> its procedure's analysis
  if (auto campaign =
          acq::parseCampaignConfig(record->info.campaignText, record->info.campaignFileName, *bench)) {
    if (auto plan = acq::expandPlan(*campaign, *bench)) {
      measurement = measurementOrdinals(*plan);
      for (const auto& seq : plan->sequences) analysisTags[seq.index] = seq.analysis;
    }
  }
  auto sequences = store.sequences(session);
  if (!sequences) return tl::unexpected(sequences.error());
  std::map<std::int64_t, db::SequenceId> ids;
  for (const auto& s : *sequences) ids[s.sequence.info.ordinal] = s.sequence.id;
  auto replayed = db::replay(store, session);
  if (!replayed) return tl::unexpected(replayed.error());

  std::vector<SequenceAnalysis> out;
  for (const auto& seq : *replayed) {
    SequenceAnalysis a;
    a.ordinal = seq.ordinal;
    a.name = seq.procedureName;
    if (auto it = ids.find(seq.ordinal); it != ids.end()) a.sequenceId = it->second;
    std::vector<const db::ReplayPoint*> points;
    const auto m = measurement.find(seq.ordinal);
    for (const auto& p : seq.points) {
      if (m == measurement.end() || m->second.count(p.positionOrdinal) > 0) points.push_back(&p);
    }
    Result<nlohmann::json> result = fail(Errc::NotUsable, "");
    a.kind = analysisTagOf(seq, analysisTags);
    if (a.kind == acq::analysis_tag::kNone) {
      result = fail(Errc::NotUsable, "analyse = false in the campaign");
    } else if (a.kind == acq::analysis_tag::kSCurve) {
      result = analyseScurve(seq, points, *geometry, options);
    } else {
      result = analyseRandom(points);
    }
    if (result) {
      a.result = std::move(*result);
    } else {
      a.error = result.error().message;
    }
    a.result["sequence"] = seq.ordinal;
    a.result["name"] = seq.procedureName;
    out.push_back(std::move(a));
  }
  return out;
}

void printAnalysis(const std::vector<SequenceAnalysis>& results, bool json) {
  for (const auto& a : results) {
    if (json) {
      nlohmann::json j = a.result;
      j["event"] = "analysis";
      j["kind"] = a.kind;
      if (!a.error.empty()) j["error"] = a.error;
      fmt::print("{}\n", j.dump());
      continue;
    }
    if (!a.error.empty()) {
      fmt::print("sequence {} '{}' ({}): not analysed: {}\n", a.ordinal, a.name, a.kind, a.error);
      continue;
    }
    const auto& r = a.result;
    if (a.kind == acq::analysis_tag::kSCurve) {
      fmt::print(
          "sequence {} '{}' S-curve along {} ({} truth, {} positions): A = {:.6f} px (se {:.6f}), "
          "phi = {:+.6f} rad, B = {:+.6f} px\n",
          a.ordinal, a.name, r["axis"].get<std::string>() == "outer" ? "x" : "y",
          r["method"].get<std::string>(), r["positions"].get<int>(), r["amplitude_px"].get<double>(),
          r["amplitude_se_px"].get<double>(), r["phase_rad"].get<double>(), r["offset_px"].get<double>());
      if (r.contains("improvement_percent")) {
        fmt::print("  compensation: std before {:.6f} px, after {:.6f} px, improvement {:.2f} %\n",
                   r["std_before_px"].get<double>(), r["std_after_px"].get<double>(),
                   r["improvement_percent"].get<double>());
      } else if (r.contains("compensation_error")) {
        fmt::print("  compensation not possible: {}\n", r["compensation_error"].get<std::string>());
      }
      if (!r["fit_usable"].get<bool>())
        fmt::print("  fit not usable: {}\n", r.value("fit_reason", std::string{}));
    } else {
      fmt::print("sequence {} '{}' random error over {} positions: mean std x {:.6f} px, y {:.6f} px\n",
                 a.ordinal, a.name, r["positions"].get<int>(), r["mean_std_x_px"].get<double>(),
                 r["mean_std_y_px"].get<double>());
    }
  }
}

Status storeAnalysis(db::Store& store, db::SessionId session, const std::vector<SequenceAnalysis>& results) {
  for (const auto& a : results) {
    if (!a.error.empty()) continue;
    auto id = store.addAnalysisResult(session, a.sequenceId, a.kind, a.result.dump());
    if (!id) return tl::unexpected(id.error());
  }
  return {};
}

struct RunArgs {
  CommonArgs common;
  std::string campaignPath;
  bool dryRun = false;
  bool json = false;
  bool quiet = false;
  AnalysisOptions analysis;
};

ProgressStyle styleOf(bool json, bool quiet) {
  if (json) return ProgressStyle::Json;
  if (quiet) return ProgressStyle::Quiet;
  return ProgressStyle::Auto;
}

// The common tail of run and resume: analysis, stored results, `session N`.
int finishRun(std::string_view command, db::Store& store, const acq::RunOutcome& outcome,
              const RunArgs& args) {
  int code = outcome.status == db::SessionStatus::Completed ? kExitOk : kExitFailed;
  if (outcome.status == db::SessionStatus::Completed) {
    auto results = analyseStored(store, outcome.session, args.analysis);
    if (!results) {
      fmt::print(stderr, "starbench {}: analysis of session {}: {}\n", command, outcome.session,
                 results.error().message);
      code = kExitFailed;
    } else {
      printAnalysis(*results, args.json);
      if (auto ok = storeAnalysis(store, outcome.session, *results); !ok) {
        fmt::print(stderr, "starbench {}: storing the analysis: {}\n", command, ok.error().message);
        code = kExitFailed;
      }
    }
  } else {
    fmt::print(stderr, "starbench {}: session {} {}: {}\n", command, outcome.session,
               db::toString(outcome.status), outcome.reason);
  }
  std::fflush(stdout);
  fmt::print("session {}\n", outcome.session);
  return code;
}

// The second signal stops now (signals.h); the first waits for the position boundary.
acq::RunnerOptions stopOptions() {
  acq::RunnerOptions options;
  options.stopNow = &stopNowFlag();
  return options;
}

// The session's lease goes back once its status is final; a failure to give it back only means
// the next `resume` finds a dead holder and takes over.
int releaseLease(std::string_view command, db::Store& store, db::SessionId session, int code) {
  if (auto released = store.releaseSession(session); !released) {
    fmt::print(stderr, "starbench {}: giving back the lease of session {}: {}\n", command, session,
               released.error().message);
  }
  return code;
}

int runCampaign(const RunArgs& args) {
  constexpr std::string_view kCommand = "run";
  if (auto method = parseMethod(args.analysis.method); !method) return reportError(kCommand, method.error());
  auto bench = loadBenchSource(args.common.benchPath);
  if (!bench) return reportError(kCommand, bench.error());
  auto campaignText = acq::readTextFile(args.campaignPath);
  if (!campaignText)
    return reportError(kCommand, Error{Errc::Config, "campaign file " + campaignText.error().message});
  auto campaign = acq::parseCampaignConfig(*campaignText, args.campaignPath, bench->config);
  if (!campaign) return reportError(kCommand, campaign.error());
  auto plan = acq::expandPlan(*campaign, bench->config);
  if (!plan) return reportError(kCommand, Error{Errc::Config, plan.error().message});
  const std::string origin = benchOrigin(bench->fileName);
  if (auto s = acq::checkPlanMotion(*plan, bench->config.turntable, origin); !s)
    return reportError(kCommand, s.error());
  for (const auto& warning : acq::planWarnings(*plan, bench->config))
    fmt::print(stderr, "starbench {}: warning: {}\n", kCommand, warning);
  if (args.dryRun) {
    fmt::print("{}", acq::describePlan(*plan, bench->config));
    return kExitOk;
  }

  auto store = db::Store::open(args.common.dbPath);
  if (!store) return reportError(kCommand, Error{Errc::Config, "store: " + store.error().message});
  auto wiring = wireBench(bench->config, origin);
  if (!wiring) return reportError(kCommand, wiring.error());

  db::SessionInfo info;
  info.campaignFileName = args.campaignPath;
  info.campaignText = *campaignText;
  info.benchFileName = bench->fileName;
  info.benchText = bench->text;
  info.softwareVersion = std::string("starbench ") + STARBENCH_VERSION;
  info.sensor.model = bench->config.sensor.model;
  info.sensor.serial = bench->config.sensor.serialNumber;
  info.sensor.frameRateHz = bench->config.sensor.frameRateHz;
  info.sensor.exposureUs = bench->config.sensor.exposure.count();
  info.operatorName = campaign->operatorName;
  info.notes = campaign->notes;

  const auto& stop = installStopHandlers();
  auto renderer = makeProgressRenderer(styleOf(args.json, args.quiet));
  LoggingProgress progress(renderer.get(), args.common.dbPath);
  // The new session is leased to this process from its first row (Store::createSession).
  acq::CampaignRunner runner(*plan, bench->config, wiring->instruments(), *store, progress, stop,
                             stopOptions());
  auto outcome = runner.run(info);
  if (!outcome) return reportError(kCommand, Error{Errc::Storage, outcome.error().message});
  const int code = finishRun(kCommand, *store, *outcome, args);
  return releaseLease(kCommand, *store, outcome->session, code);
}

struct ResumeArgs {
  RunArgs run;
  db::SessionId session = 0;
};

int resumeSession(const ResumeArgs& args) {
  constexpr std::string_view kCommand = "resume";
  auto store = db::Store::open(args.run.common.dbPath, db::OpenMode::OpenExisting);
  if (!store) return reportError(kCommand, Error{Errc::Config, "store: " + store.error().message});
  auto record = store->session(args.session);
  if (!record) return reportError(kCommand, Error{Errc::Config, record.error().message});
  if (record->status == db::SessionStatus::Completed) {
    fmt::print(stderr, "starbench resume: session {} is already completed\n", args.session);
    return kExitUsage;
  }
  // One writer per session, before anything moves: a second `resume` stops here.
  auto claim = store->claimSession(args.session);
  if (!claim) return reportError(kCommand, claim.error());
  if (claim->tookOver) fmt::print(stderr, "starbench resume: {}\n", claim->message);
  // Read again under the lease: another `resume` may have completed it just before.
  record = store->session(args.session);
  if (!record) return releaseLease(kCommand, *store, args.session, reportError(kCommand, record.error()));
  if (record->status == db::SessionStatus::Completed) {
    fmt::print(stderr, "starbench resume: session {} is already completed\n", args.session);
    return releaseLease(kCommand, *store, args.session, kExitUsage);
  }
  // From here on the lease is ours: every refusal gives it back, or the next `resume` would record
  // a spurious takeover of this (living, then exited) process's lease.
  auto refuse = [&](const Error& error) {
    return releaseLease(kCommand, *store, args.session, reportError(kCommand, error));
  };
  // The stored bench decides the physics and the plan; --bench only changes how the instruments
  // are reached (a served simulated bench, a re-plugged adapter).
  Result<acq::BenchConfig> bench =
      storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion);
  std::string origin =
      benchOrigin(record->info.benchFileName) + " as stored with session " + std::to_string(args.session);
  if (auto note = legacyBenchNote(record->info.benchFileName, record->info.benchText))
    fmt::print(stderr, "starbench {}: note: session {}: {}\n", kCommand, args.session, *note);
  if (!args.run.common.benchPath.empty()) {
    auto source = loadBenchSource(args.run.common.benchPath);
    if (!source) return refuse(source.error());
    bench = source->config;
    origin = benchOrigin(source->fileName);
  }
  if (!bench) return refuse(bench.error());
  auto campaign = acq::parseCampaignConfig(record->info.campaignText, record->info.campaignFileName, *bench);
  if (!campaign) return refuse(campaign.error());
  auto plan = acq::expandPlan(*campaign, *bench);
  if (!plan) return refuse(Error{Errc::Config, plan.error().message});
  if (auto s = acq::checkPlanMotion(*plan, bench->turntable, origin); !s) return refuse(s.error());
  auto wiring = wireBench(*bench, origin);
  if (!wiring) return refuse(wiring.error());

  const auto& stop = installStopHandlers();
  auto renderer = makeProgressRenderer(styleOf(args.run.json, args.run.quiet));
  LoggingProgress progress(renderer.get(), args.run.common.dbPath);
  acq::CampaignRunner runner(*plan, *bench, wiring->instruments(), *store, progress, stop, stopOptions());
  auto outcome = runner.resume(args.session);
  if (!outcome) {
    const int code = reportError(kCommand, Error{Errc::Storage, outcome.error().message});
    return releaseLease(kCommand, *store, args.session, code);
  }
  const int code = finishRun(kCommand, *store, *outcome, args.run);
  return releaseLease(kCommand, *store, outcome->session, code);
}

struct AnalyseArgs {
  CommonArgs common;
  db::SessionId session = 0;
  AnalysisOptions analysis;
  bool json = false;
  bool store = false;
};

int analyseCommand(const AnalyseArgs& args) {
  constexpr std::string_view kCommand = "analyse";
  if (auto method = parseMethod(args.analysis.method); !method) return reportError(kCommand, method.error());
  auto store = args.store ? db::Store::open(args.common.dbPath, db::OpenMode::OpenExisting)
                          : db::Store::openReadOnly(args.common.dbPath);
  if (!store) return reportError(kCommand, Error{Errc::Config, "store: " + store.error().message});
  if (auto record = store->session(args.session); record) {
    if (auto note = legacyBenchNote(record->info.benchFileName, record->info.benchText))
      fmt::print(stderr, "starbench {}: note: session {}: {}\n", kCommand, args.session, *note);
  }
  auto results = analyseStored(*store, args.session, args.analysis);
  if (!results) {
    const Errc code = results.error().code == Errc::NotFound ? Errc::Config : results.error().code;
    return reportError(kCommand, Error{code, results.error().message});
  }
  printAnalysis(*results, args.json);
  if (args.store) {
    if (auto ok = storeAnalysis(*store, args.session, *results); !ok)
      return reportError(kCommand, ok.error());
  }
  return kExitOk;
}

void addAnalysisOptions(CLI::App& command, AnalysisOptions& options) {
  command.add_option("--method", options.method, "truth of the S-curve: optics | linear | joint")
      ->capture_default_str();
  command
      .add_option("--harmonics", options.harmonics, "also fit K harmonics and compensate with them (0: sine)")
      ->check(CLI::Range(0, 32))
      ->capture_default_str();
}

}  // namespace

void registerRunCommands(CLI::App& app, CommandRegistry& registry) {
  auto runArgs = std::make_shared<RunArgs>();
  auto* run = app.add_subcommand("run", "run a campaign: validate, measure, store, analyse");
  run->add_option("CAMPAIGN", runArgs->campaignPath, "campaign file (TOML)")->required();
  addDbOption(*run, runArgs->common);
  addBenchOption(*run, runArgs->common);
  run->add_flag("--dry-run", runArgs->dryRun, "print the plan and its estimated duration; move nothing");
  run->add_flag("--json", runArgs->json, "progress and results as one JSON object per line");
  run->add_flag("--quiet", runArgs->quiet, "print nothing but the results");
  addAnalysisOptions(*run, runArgs->analysis);
  run->callback([&registry, runArgs] { registry.select([runArgs] { return runCampaign(*runArgs); }); });

  auto resumeArgs = std::make_shared<ResumeArgs>();
  auto* resume = app.add_subcommand("resume", "continue an aborted or interrupted session");
  // The store checks the number, naming the sessions it has (db::Store::checkSession).
  resume->add_option("SESSION", resumeArgs->session, "session number")->required();
  addDbOption(*resume, resumeArgs->run.common);
  addBenchOption(*resume, resumeArgs->run.common);
  resume->add_flag("--json", resumeArgs->run.json, "progress and results as one JSON object per line");
  resume->add_flag("--quiet", resumeArgs->run.quiet, "print nothing but the results");
  addAnalysisOptions(*resume, resumeArgs->run.analysis);
  resume->callback(
      [&registry, resumeArgs] { registry.select([resumeArgs] { return resumeSession(*resumeArgs); }); });

  auto analyseArgs = std::make_shared<AnalyseArgs>();
  auto* analyse = app.add_subcommand("analyse", "re-run the analysis on a stored session");
  analyse->alias("analyze");
  analyse->add_option("SESSION", analyseArgs->session, "session number")->required();
  addDbOption(*analyse, analyseArgs->common);
  addAnalysisOptions(*analyse, analyseArgs->analysis);
  analyse->add_flag("--json", analyseArgs->json, "one JSON object per sequence");
  analyse->add_flag("--store", analyseArgs->store, "also add the results to the analysis-results table");
  analyse->callback(
      [&registry, analyseArgs] { registry.select([analyseArgs] { return analyseCommand(*analyseArgs); }); });
}

}  // namespace sb::app
