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

namespace sb::acq {
namespace {

// What the stored campaign says about one sequence.
struct SequenceLabels {
  std::string procedure;
  std::string analysis;
  std::size_t plannedPositions = 0;
  // The ordinals of the reference revisits, ascending; every other position is a measurement.
  // Not a role per position: a big session's plan has tens of thousands of them, few revisits.
  std::vector<std::int64_t> references;
};

struct CampaignLabels {
  std::map<std::int64_t, SequenceLabels> sequences;  // sequence ordinal -> labels
  double starMagnitude = 0.0;
  devices::SpectralBand band;
};

Result<CampaignLabels> labelsFromCampaign(const db::SessionRecord& session, const BenchConfig& bench) {
  auto campaign = parseCampaignConfig(session.info.campaignText, session.info.campaignFileName, bench);
  if (!campaign) return tl::unexpected(campaign.error());
  CampaignLabels labels;
  labels.starMagnitude = campaign->starMagnitude;
  labels.band = campaign->band;
  // A sequence at a time: the labels are small, the whole plan of a big session is not.
  const auto expanded = forEachPlannedSequence(*campaign, [&](const PlannedSequence& planned) {
    SequenceLabels& sequence = labels.sequences[planned.index];
    sequence.procedure = planned.kind;
    sequence.analysis = planned.analysis;
    sequence.plannedPositions = static_cast<std::size_t>(planned.measurementCount());
    for (const PlannedPosition& position : planned.positions)
      if (position.role == PositionRole::Reference) sequence.references.push_back(position.ordinal);
    std::sort(sequence.references.begin(), sequence.references.end());
  });
  if (!expanded) return tl::unexpected(expanded.error());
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

// The first line of a (possibly multi-line) configuration error, for a one-sentence note.
std::string firstLine(const std::string& message) {
  return message.substr(0, message.find('\n'));
}

// The analysis compares the bound with the random error of these sequences' measurement positions,
// so the star's signal is measured over the same positions.
bool comparedWithTheBound(std::string_view analysisTag) {
  return analysisTag == analysis_tag::kRandomError || analysisTag == analysis_tag::kGrid;
}

// The star's signal as a real sensor measured it: per sample the grey sum less the background
// under the pixels it sums (the ICD's grey sum is of raw grey, background not subtracted).
struct MeasuredSignal {
  double sumGrey = 0.0;
  std::size_t samples = 0;
  void add(const db::SampleRecord& sample, double backgroundGrey) {
    sumGrey += static_cast<double>(sample.greySum) - backgroundGrey * static_cast<double>(sample.pixelCount);
    ++samples;
  }
};

}  // namespace

Result<analysis::PhotometricParams> dataSheetPhotometry(const SensorDataSheet& sheet, double meanSignalGrey) {
  if (!std::isfinite(meanSignalGrey) || meanSignalGrey <= 0.0) {
    return fail(Errc::InvalidArgument,
                fmt::format("the measured grey sums less the background under their pixels average {} grey: "
                            "no star signal (is [sensor.photometry] background_mean_grey {} right?)",
                            meanSignalGrey, sheet.backgroundMeanGrey));
  }
  analysis::PhotometricParams photometry;
  // The grey sum is what the sensitive areas collected, about FF of the spot's energy on full
  // pixels (analysis/pixel_model.h), which is what the bound takes.
  photometry.signalElectrons = meanSignalGrey * sheet.gainEPerGrey / sheet.fillFactor;
  photometry.sigmaPx = sheet.sigmaPx;
  photometry.backgroundElectrons = sheet.backgroundMeanGrey * sheet.gainEPerGrey;
  photometry.readNoiseElectrons = sheet.readNoiseE;
  photometry.area = sheet.area;
  photometry.fillFactor = sheet.fillFactor;
  photometry.windowSidePx = sheet.centroidWindowPx;
  if (auto valid = photometry.validate(); !valid) return tl::unexpected(valid.error());
  return photometry;
}

Result<analysis::PhotometricParams> simulatedSensorPhotometry(const BenchConfig& bench, double magnitude,
                                                              const devices::SpectralBand& band,
                                                              const SensorPhotometryModel& sensorPhotometry) {
  if (!sensorPhotometry) return fail(Errc::InvalidArgument, "no model of the simulated sensor's photometry");
  // The star simulator's fixed calibration offset is part of the light the simulated sensor sees.
  const double presented = bench.starSimulator.link.kind == LinkKind::Sim
                               ? magnitude + bench.starSimulator.sim.magnitudeOffset
                               : magnitude;
  return sensorPhotometry(sensorSimParams(bench, bench.seed), presented, band);
}

namespace {

// A stored sequence labelled from the stored campaign (or, without it, from its scanned axis);
// positions carry no time yet (timeS is relative to the session's first start).
analysis::SequenceRecord labelledSequence(const db::ReplaySequence& stored,
                                          const Result<CampaignLabels>& labels,
                                          std::vector<std::string>* notes) {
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
    if (labels && notes != nullptr) {
      notes->push_back(
          fmt::format("sequence {} '{}' is not in the stored campaign's plan: tagged from its "
                      "scanned axis, every position a measurement",
                      stored.ordinal, stored.procedureName));
    }
    sequence.procedure = "unknown";
    sequence.analysis = std::string(fallbackTag(stored.scannedAxis));
    sequence.plannedPositions = stored.points.size();
  }
  sequence.positions.reserve(stored.points.size());
  for (const db::ReplayPoint& point : stored.points) {
    analysis::PositionRecord position;
    position.ordinal = point.positionOrdinal;
    if (planned != nullptr &&
        std::binary_search(planned->references.begin(), planned->references.end(), point.positionOrdinal)) {
      position.role = analysis::PositionRole::Reference;
    }
    position.outerDeg = point.commandedOuterDeg;
    position.innerDeg = point.commandedInnerDeg;
    // A failed position's stats are empty (count 0), as the analysis expects.
    position.stats = analysis::PositionStats{point.stats.meanXPx, point.stats.meanYPx, point.stats.stdXPx,
                                             point.stats.stdYPx, point.stats.count};
    sequence.positions.push_back(position);
  }
  return sequence;
}

double secondsSince(std::int64_t startNs, std::int64_t firstStartNs) {
  return static_cast<double>(startNs - firstStartNs) * 1e-9;
}

// What the facts need of every sequence before the first is analysed, when the store cannot say
// it in one query: the star's measured signal (a real sensor's data sheet) and the reference
// revisits (the drift correction). A pass of its own over the session.
struct FirstPass {
  std::int64_t firstStartNs = std::numeric_limits<std::int64_t>::max();
  MeasuredSignal signal;
  std::vector<analysis::PositionRecord> references;
  std::vector<std::int64_t> referenceStartsNs;
};

Result<FirstPass> firstPass(const db::SessionReader& store, db::SessionId session,
                            const Result<CampaignLabels>& labels, const SensorDataSheet* sheet,
                            bool references) {
  FirstPass out;
  auto status = db::forEachReplaySequence(store, session, [&](db::ReplaySequence&& stored) -> Status {
    const analysis::SequenceRecord sequence = labelledSequence(stored, labels, nullptr);
    for (std::size_t k = 0; k < stored.points.size(); ++k) {
      const db::ReplayPoint& point = stored.points[k];
      const analysis::PositionRecord& position = sequence.positions[k];
      out.firstStartNs = std::min(out.firstStartNs, point.startedHostNs);
      if (references && position.role == analysis::PositionRole::Reference) {
        out.references.push_back(position);
        out.referenceStartsNs.push_back(point.startedHostNs);
      }
      if (sheet != nullptr && point.complete && position.role == analysis::PositionRole::Measurement &&
          comparedWithTheBound(sequence.analysis)) {
        auto samples = store.samples(point.positionId);
        if (!samples) return tl::unexpected(samples.error());
        for (const db::SampleRecord& sample : *samples) out.signal.add(sample, sheet->backgroundMeanGrey);
      }
    }
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  for (std::size_t k = 0; k < out.references.size(); ++k)
    out.references[k].timeS = secondsSince(out.referenceStartsNs[k], out.firstStartNs);
  return out;
}

}  // namespace

Result<StreamedSession> streamStoredSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                   const BenchConfig& bench,
                                                   const SensorPhotometryModel& sensorPhotometry,
                                                   const SessionStreamOptions& options,
                                                   const std::function<Status(StoredSessionFacts&&)>& onFacts,
                                                   const SequenceHandler& onSequence) {
  auto record = store.session(session);
  if (!record) return tl::unexpected(record.error());
  auto geometry = benchGeometry(bench);
  if (!geometry) return tl::unexpected(geometry.error());

  // BenchGeometry has no default: the records are built around it.
  StoredSessionFacts facts{
      .records = analysis::SessionRecords{.session = session,
                                          .completed = record->status == db::SessionStatus::Completed,
                                          .geometry = std::move(*geometry),
                                          .knownOffsetXPx = std::nullopt,
                                          .knownOffsetYPx = std::nullopt,
                                          .photometry = std::nullopt,
                                          .photometrySource = {},
                                          .photometryMissing = {},
                                          .sequences = {}},
      .referenceRevisits = {}};
  analysis::SessionRecords& records = facts.records;
  StreamedSession out;

  auto labels = labelsFromCampaign(*record, bench);
  if (!labels) {
    out.labelledFromCampaign = false;
    out.notes.push_back(fmt::format(
        "the stored campaign {} no longer reads with this version ({}): sequences are tagged from their "
        "scanned axis (outer / inner: scurve, else random_error), every position is a measurement",
        record->info.campaignFileName, firstLine(labels.error().message)));
  }

  // A real sensor with a data sheet: the star's signal from the grey sums it measured.
  const bool simulatedSensor = bench.sensor.link.kind == LinkKind::Sim;
  const SensorDataSheet* sheet =
      !simulatedSensor && bench.sensor.photometry ? &*bench.sensor.photometry : nullptr;

  // Times are relative to the session's first start, which the facts' first pass or the store
  // gives before any sequence is read.
  std::int64_t firstStartNs = 0;
  MeasuredSignal signal;
  if (sheet != nullptr || options.referenceRevisits) {
    auto first = firstPass(store, session, labels, sheet, options.referenceRevisits);
    if (!first) return tl::unexpected(first.error());
    firstStartNs = first->firstStartNs;
    signal = first->signal;
    facts.referenceRevisits = std::move(first->references);
  } else {
    auto first = store.firstPositionStartNs(session);
    if (!first) return tl::unexpected(first.error());
    firstStartNs = first->value_or(0);
  }

  // The photometry's note comes after the sequences' notes, as the session is read.
  std::optional<std::string> photometryNote;
  const auto noPhotometry = [&](std::string reason) {
    photometryNote = "no photometry for the Cramér-Rao bound: " + reason;
    records.photometryMissing = std::move(reason);
  };
  // A simulated sensor renders every star with the optics and axis signs benchGeometry() builds
  // the records' geometry from (sensorSimParams() takes the same fields), so the image's offset
  // from the geometry's image point is known: zero (docs/store.md, "Session records").
  if (simulatedSensor) {
    records.knownOffsetXPx = 0.0;
    records.knownOffsetYPx = 0.0;
    if (!labels) {
      noPhotometry("the star's magnitude and band come from the stored campaign, which does not read");
    } else if (auto photometry =
                   simulatedSensorPhotometry(bench, labels->starMagnitude, labels->band, sensorPhotometry)) {
      records.photometry = *photometry;
      records.photometrySource = "simulated sensor";
    } else {
      noPhotometry(photometry.error().message);
    }
  } else if (sheet == nullptr) {
    noPhotometry(
        "the sensor is real and the stored bench has no [sensor.photometry] table (gain_e_per_grey, "
        "read_noise_e, sigma_px; optional fill_factor, sensitive_area, background_mean_grey, "
        "centroid_window_px)");
  } else if (signal.samples == 0) {
    noPhotometry(
        "no measurement position of a random-error or grid sequence stored a sample, whose grey sum "
        "would give the star's signal");
  } else if (auto photometry =
                 dataSheetPhotometry(*sheet, signal.sumGrey / static_cast<double>(signal.samples))) {
    records.photometry = *photometry;
    records.photometrySource = fmt::format(
        "bench file [sensor.photometry], signal from the mean grey sum of {} samples", signal.samples);
  } else {
    noPhotometry(photometry.error().message);
  }

  if (auto taken = onFacts(std::move(facts)); !taken) return tl::unexpected(taken.error());
  auto status = db::forEachReplaySequence(store, session, [&](db::ReplaySequence&& stored) -> Status {
    analysis::SequenceRecord sequence = labelledSequence(stored, labels, &out.notes);
    for (std::size_t k = 0; k < stored.points.size(); ++k)
      sequence.positions[k].timeS = secondsSince(stored.points[k].startedHostNs, firstStartNs);
    return onSequence(std::move(sequence), stored.sequenceId);
  });
  if (!status) return tl::unexpected(status.error());
  if (photometryNote) out.notes.push_back(std::move(*photometryNote));
  return out;
}

Result<StoredSessionRecords> readStoredSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                      const BenchConfig& bench,
                                                      const SensorPhotometryModel& sensorPhotometry) {
  std::optional<analysis::SessionRecords> records;
  std::map<std::int64_t, db::SequenceId> sequenceIds;
  auto streamed = streamStoredSessionRecords(
      store, session, bench, sensorPhotometry, {},
      [&](StoredSessionFacts&& facts) -> Status {
        records = std::move(facts.records);
        return {};
      },
      [&](analysis::SequenceRecord&& sequence, db::SequenceId id) -> Status {
        sequenceIds[sequence.ordinal] = id;
        records->sequences.push_back(std::move(sequence));
        return {};
      });
  if (!streamed) return tl::unexpected(streamed.error());
  return StoredSessionRecords{std::move(*records), std::move(sequenceIds), streamed->labelledFromCampaign,
                              std::move(streamed->notes)};
}

Result<analysis::SessionRecords> readSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                    const BenchConfig& bench,
                                                    const SensorPhotometryModel& sensorPhotometry) {
  auto read = readStoredSessionRecords(store, session, bench, sensorPhotometry);
  if (!read) return tl::unexpected(read.error());
  return std::move(read->records);
}

}  // namespace sb::acq
