// `starbench model export SESSION --out FILE.json`: the session's compensation models (and its
// calibration, when it has a grid) as the file a sensor's on-board software loads
// (docs/model-file.md). The models are those of the session's analysis (session_analysis_run.h):
// the centre scans along x and y, or the scan named by --sequence for its own image axis.

#include <fmt/core.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <optional>
#include <string>

#include "acquisition/campaign_config.h"
#include "commands.h"
#include "db/model_file.h"
#include "session_analysis_run.h"
#include "wiring.h"

namespace sb::app {
namespace {

struct ModelExportArgs {
  CommonArgs common;
  db::SessionId session = 0;
  std::string sequence;  // empty: the centre scans
  std::string outPath;
  AnalysisCliOptions analysis;
};

const analysis::ScurveScanResult* findScan(const analysis::SessionAnalysis& a, std::string_view name) {
  for (const auto& s : a.scurves) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

// The centre scan along one image axis, as the analysis chose it (SessionAnalysis::centreModels).
const analysis::ScurveScanResult* centreScan(const analysis::SessionAnalysis& a, analysis::ScanAxis axis) {
  for (const auto& s : a.scurves) {
    if (s.scannedAxis == axis && std::abs(s.outerDeg) < 1e-9 && std::abs(s.innerDeg) < 1e-9) return &s;
  }
  return nullptr;
}

db::AxisCompensationModel axisModel(const analysis::ScurveScanResult& scan) {
  if (scan.harmonic) return db::axisModelFromHarmonics(*scan.harmonic, scan.name);
  return db::axisModelFromSine(scan.sine, scan.name);
}

void widen(std::optional<db::AngleRangeDeg>& range, double deg) {
  if (!range) {
    range = db::AngleRangeDeg{deg, deg};
    return;
  }
  range->minDeg = std::min(range->minDeg, deg);
  range->maxDeg = std::max(range->maxDeg, deg);
}

// Where the model was measured and checked: the angles its own scans covered, and the largest
// field angle at which the session's Table 2 shows the centre model still improving the std
// (else the source scans' own field angle).
db::FieldRegion fieldRegion(const analysis::SessionAnalysis& a, const analysis::ScurveScanResult& x,
                            const analysis::ScurveScanResult& y) {
  db::FieldRegion region;
  for (const auto* scan : {&x, &y}) {
    for (const auto& p : scan->points) {
      const bool outer = scan->scannedAxis == analysis::ScanAxis::Outer;
      widen(outer ? region.outerDeg : region.innerDeg, p.commandedDeg);
    }
    widen(scan->scannedAxis == analysis::ScanAxis::Outer ? region.innerDeg : region.outerDeg,
          scan->scannedAxis == analysis::ScanAxis::Outer ? scan->innerDeg : scan->outerDeg);
  }
  double maxField = std::max(x.fieldAngleDeg, y.fieldAngleDeg);
  if (a.fieldTable) {
    for (const auto& row : a.fieldTable->rows) {
      if (row.improvementCentreModelPct && *row.improvementCentreModelPct > 0.0)
        maxField = std::max(maxField, row.fieldAngleDeg);
    }
  }
  region.maxFieldAngleDeg = maxField;
  return region;
}

int exportModel(const ModelExportArgs& args) {
  constexpr std::string_view kCommand = "model export";
  auto store = db::Store::openReadOnly(args.common.dbPath);
  if (!store) return reportError(kCommand, Error{Errc::Config, "store: " + store.error().message});
  auto record = store->session(args.session);
  if (!record) return reportError(kCommand, Error{Errc::Config, record.error().message});
  auto run = analyseStoredSession(*store, args.session, args.analysis);
  if (!run) return reportError(kCommand, run.error());
  const auto& a = run->result;

  const analysis::ScurveScanResult* x = centreScan(a, analysis::ScanAxis::Outer);
  const analysis::ScurveScanResult* y = centreScan(a, analysis::ScanAxis::Inner);
  if (!args.sequence.empty()) {
    const auto* named = findScan(a, args.sequence);
    if (named == nullptr) {
      return reportError(kCommand,
                         Error{Errc::Config, fmt::format("session {} has no analysed S-curve sequence '{}'",
                                                         args.session, args.sequence)});
    }
    (named->scannedAxis == analysis::ScanAxis::Outer ? x : y) = named;
  }
  if (x == nullptr || y == nullptr) {
    return reportError(
        kCommand,
        Error{Errc::Config,
              fmt::format("session {} has no analysed S-curve scan along {} starting at outer = inner = 0 "
                          "(name one with --sequence)",
                          args.session, x == nullptr ? "x (outer frame)" : "y (inner frame)")});
  }
  for (const auto* scan : {x, y}) {
    if (!scan->fitUsable || !scan->stdAfterPx) {
      return reportError(kCommand,
                         Error{Errc::Config, fmt::format("the fit of '{}' is not usable for compensation: {}",
                                                         scan->name, scan->fitNote)});
    }
  }

  db::CompensationModelFile file;
  file.phaseReference = db::PhaseReference::EstimatedPosition;
  file.x = axisModel(*x);
  file.y = axisModel(*y);
  file.validFor.sensorModel = record->info.sensor.model;
  file.validFor.sensorSerial = record->info.sensor.serial;
  file.validFor.field = fieldRegion(a, *x, *y);
  auto bench = storedBench(record->info.benchFileName, record->info.benchText, record->info.softwareVersion);
  if (!bench) return reportError(kCommand, bench.error());
  auto campaign = acq::parseCampaignConfig(record->info.campaignText, record->info.campaignFileName, *bench);
  if (!campaign) return reportError(kCommand, campaign.error());
  file.validFor.starMagnitude = campaign->starMagnitude;
  file.validFor.bandMinNm = campaign->band.loNm;
  file.validFor.bandMaxNm = campaign->band.hiNm;
  file.source.session = args.session;
  file.source.campaignSha256 = record->campaignSha256;
  file.source.benchSha256 = record->benchSha256;
  file.source.createdUtc = db::utcNowIso8601();
  file.source.programVersion = std::string("starbench ") + STARBENCH_VERSION;
  file.analysis.method = run->options.method;
  file.analysis.harmonics = run->options.harmonics;
  if (a.calibration && a.calibration->result.before.calibration.usable) {
    const auto& c = *a.calibration;
    file.calibration = db::modelCalibrationFrom(c.result.before.calibration, c.name);
    if (c.result.before.accuracy) file.calibration->accuracyBeforeArcsec = c.result.before.accuracy->rms;
    if (c.result.after && c.result.after->accuracy)
      file.calibration->accuracyAfterArcsec = c.result.after->accuracy->rms;
  }
  file.notes = fmt::format("campaign {} ({}), started {}", campaign->name, record->info.campaignFileName,
                           record->info.startedUtc);
  if (auto written = db::writeModelFile(args.outPath, file); !written)
    return reportError(kCommand, written.error());
  fmt::print(
      "model of session {} written to {}: x from '{}' ({}), y from '{}' ({}){}\n", args.session, args.outPath,
      x->name, x->harmonic ? fmt::format("{} harmonics", x->harmonic->terms.size()) : std::string("sine"),
      y->name, y->harmonic ? fmt::format("{} harmonics", y->harmonic->terms.size()) : std::string("sine"),
      file.calibration ? fmt::format(", calibration from '{}'", file.calibration->sourceSequence)
                       : std::string{});
  return kExitOk;
}

}  // namespace

void registerModelExport(CLI::App& model, CommandRegistry& registry) {
  auto args = std::make_shared<ModelExportArgs>();
  auto* exp = model.add_subcommand(
      "export", "write a session's compensation models (and calibration) as a model file for the sensor");
  exp->add_option("SESSION", args->session, "session number")->required();
  exp->add_option("--sequence", args->sequence,
                  "take this scan's model for its image axis instead of the centre scan");
  exp->add_option("--out", args->outPath, "the model file to write (JSON, docs/model-file.md)")->required();
  addDbOption(*exp, args->common);
  addAnalysisOptions(*exp, args->analysis, false);
  exp->callback([&registry, args] { registry.select([args] { return exportModel(*args); }); });
}

}  // namespace sb::app
