#include "acquisition/session_records.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <utility>

#include "acquisition/campaign_config.h"
#include "acquisition/plan.h"
#include "db/replay.h"
#include "devices/sim/sensor_model.h"

namespace sb::acq {
namespace {

// What the stored campaign says about one sequence.
struct SequenceLabels {
  std::string procedure;
  std::string analysis;
  std::size_t plannedPositions = 0;
  std::map<std::int64_t, PositionRole> roles;  // position ordinal -> role
};

struct CampaignLabels {
  std::map<std::int64_t, SequenceLabels> sequences;  // sequence ordinal -> labels
  double starMagnitude = 0.0;
  devices::SpectralBand band;
};

Result<CampaignLabels> labelsFromCampaign(const db::SessionRecord& session, const BenchConfig& bench) {
  auto campaign = parseCampaignConfig(session.info.campaignText, session.info.campaignFileName, bench);
  if (!campaign) return tl::unexpected(campaign.error());
  auto plan = expandPlan(*campaign, bench);
  if (!plan) return tl::unexpected(plan.error());
  CampaignLabels labels;
  labels.starMagnitude = campaign->starMagnitude;
  labels.band = campaign->band;
  for (const PlannedSequence& planned : plan->sequences) {
    SequenceLabels& sequence = labels.sequences[planned.index];
    sequence.procedure = planned.kind;
    sequence.analysis = planned.analysis;
    sequence.plannedPositions = static_cast<std::size_t>(planned.measurementCount());
    for (const PlannedPosition& position : planned.positions)
      sequence.roles[position.ordinal] = position.role;
  }
  return labels;
}

// As sessions were analysed before procedure tags existed: a scan of one axis is an S-curve.
std::string_view fallbackTag(const std::string& scannedAxis) {
  return scannedAxis == "outer" || scannedAxis == "inner" ? analysis_tag::kSCurve
                                                          : analysis_tag::kRandomError;
}

std::optional<analysis::ScanAxis> scanAxisOf(const std::string& scannedAxis) {
  if (scannedAxis == "outer") return analysis::ScanAxis::Outer;
  if (scannedAxis == "inner") return analysis::ScanAxis::Inner;
  return std::nullopt;
}

analysis::PositionRole toAnalysis(PositionRole role) {
  return role == PositionRole::Reference ? analysis::PositionRole::Reference
                                         : analysis::PositionRole::Measurement;
}

// The first line of a (possibly multi-line) configuration error, for a one-sentence note.
std::string firstLine(const std::string& message) {
  return message.substr(0, message.find('\n'));
}

}  // namespace

Result<analysis::PhotometricParams> simulatedSensorPhotometry(const BenchConfig& bench, double magnitude,
                                                              const devices::SpectralBand& band) {
  auto model = devices::sim::SensorModel::create(sensorSimParams(bench, bench.seed));
  if (!model) return tl::unexpected(model.error());
  const devices::sim::SensorSimParams& p = model->params();
  const double electronsPerGrey = model->electronsPerDn();
  // The star simulator's fixed calibration offset is part of the light the simulated sensor sees.
  const double presented = bench.starSimulator.link.kind == LinkKind::Sim
                               ? magnitude + bench.starSimulator.sim.magnitudeOffset
                               : magnitude;
  const double signalElectrons =
      model->signalElectrons(presented, band.loNm, band.hiNm, bench.sensor.exposure);
  const double readNoiseGrey = std::hypot(p.noise.backgroundStdGrey, p.noise.readNoiseE / electronsPerGrey);
  analysis::PhotometricParams photometry =
      analysis::PhotometricParams::fromGrey(signalElectrons / electronsPerGrey, electronsPerGrey,
                                            readNoiseGrey, p.noise.backgroundMeanGrey, p.pixel.sigmaPx);
  photometry.area = p.pixel.area;
  photometry.fillFactor = p.pixel.fillFactor;
  photometry.windowSidePx = p.onBoard.centroidWindowPx;
  if (auto valid = photometry.validate(); !valid) return tl::unexpected(valid.error());
  return photometry;
}

Result<StoredSessionRecords> readStoredSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                      const BenchConfig& bench) {
  auto record = store.session(session);
  if (!record) return tl::unexpected(record.error());
  auto geometry = benchGeometry(bench);
  if (!geometry) return tl::unexpected(geometry.error());

  // BenchGeometry has no default: the records are built around it.
  StoredSessionRecords out{
      .records = analysis::SessionRecords{.session = session,
                                          .completed = record->status == db::SessionStatus::Completed,
                                          .geometry = std::move(*geometry),
                                          .knownOffsetXPx = std::nullopt,
                                          .knownOffsetYPx = std::nullopt,
                                          .photometry = std::nullopt,
                                          .photometrySource = {},
                                          .sequences = {}},
      .sequenceIds = {},
      .labelledFromCampaign = true,
      .notes = {}};
  analysis::SessionRecords& records = out.records;

  auto labels = labelsFromCampaign(*record, bench);
  if (!labels) {
    out.labelledFromCampaign = false;
    out.notes.push_back(fmt::format(
        "the stored campaign {} no longer reads with this version ({}): sequences are tagged from their "
        "scanned axis (outer / inner: scurve, else random_error), every position is a measurement",
        record->info.campaignFileName, firstLine(labels.error().message)));
  }

  // Every stored position's start, for times relative to the session's first position.
  std::int64_t firstStartNs = std::numeric_limits<std::int64_t>::max();
  std::vector<std::vector<std::int64_t>> startsNs;  // per sequence, per position
  auto status = db::forEachReplaySequence(store, session, [&](db::ReplaySequence&& stored) -> Status {
    analysis::SequenceRecord sequence;
    sequence.ordinal = stored.ordinal;
    sequence.name = stored.procedureName;
    sequence.scannedAxis = scanAxisOf(stored.scannedAxis);
    const SequenceLabels* planned = nullptr;
    if (labels) {
      if (auto it = labels->sequences.find(stored.ordinal); it != labels->sequences.end())
        planned = &it->second;
    }
    if (planned != nullptr) {
      sequence.procedure = planned->procedure;
      sequence.analysis = planned->analysis;
      sequence.plannedPositions = planned->plannedPositions;
    } else {
      if (labels) {
        out.notes.push_back(
            fmt::format("sequence {} '{}' is not in the stored campaign's plan: tagged from its "
                        "scanned axis, every position a measurement",
                        stored.ordinal, stored.procedureName));
      }
      sequence.procedure = "unknown";
      sequence.analysis = std::string(fallbackTag(stored.scannedAxis));
      sequence.plannedPositions = stored.points.size();
    }
    std::vector<std::int64_t>& starts = startsNs.emplace_back();
    sequence.positions.reserve(stored.points.size());
    for (const db::ReplayPoint& point : stored.points) {
      analysis::PositionRecord position;
      position.ordinal = point.positionOrdinal;
      if (planned != nullptr) {
        if (auto role = planned->roles.find(point.positionOrdinal); role != planned->roles.end()) {
          position.role = toAnalysis(role->second);
        }
      }
      position.outerDeg = point.commandedOuterDeg;
      position.innerDeg = point.commandedInnerDeg;
      // A failed position's stats are empty (count 0), as the analysis expects.
      position.stats = analysis::PositionStats{point.stats.meanXPx, point.stats.meanYPx, point.stats.stdXPx,
                                               point.stats.stdYPx, point.stats.count};
      starts.push_back(point.startedHostNs);
      firstStartNs = std::min(firstStartNs, point.startedHostNs);
      sequence.positions.push_back(position);
    }
    out.sequenceIds[stored.ordinal] = stored.sequenceId;
    records.sequences.push_back(std::move(sequence));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  for (std::size_t s = 0; s < records.sequences.size(); ++s) {
    auto& positions = records.sequences[s].positions;
    for (std::size_t k = 0; k < positions.size(); ++k) {
      positions[k].timeS = static_cast<double>(startsNs[s][k] - firstStartNs) * 1e-9;
    }
  }

  // A simulated sensor renders every star with the optics and axis signs benchGeometry() builds
  // the records' geometry from (sensorSimParams() takes the same fields), so the image's offset
  // from the geometry's image point is known: zero (docs/store.md, "Session records").
  const bool simulatedSensor = bench.sensor.link.kind == LinkKind::Sim;
  if (simulatedSensor) {
    records.knownOffsetXPx = 0.0;
    records.knownOffsetYPx = 0.0;
    if (!labels) {
      out.notes.push_back(
          "no photometry for the Cramér-Rao bound: the star's magnitude and band come from the "
          "stored campaign, which does not read");
    } else if (auto photometry = simulatedSensorPhotometry(bench, labels->starMagnitude, labels->band)) {
      records.photometry = *photometry;
      records.photometrySource = "simulated sensor";
    } else {
      out.notes.push_back("no photometry for the Cramér-Rao bound: " + photometry.error().message);
    }
  } else {
    out.notes.push_back("no photometry for the Cramér-Rao bound: the sensor is not simulated");
  }
  return out;
}

Result<analysis::SessionRecords> readSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                    const BenchConfig& bench) {
  auto read = readStoredSessionRecords(store, session, bench);
  if (!read) return tl::unexpected(read.error());
  return std::move(read->records);
}

}  // namespace sb::acq
