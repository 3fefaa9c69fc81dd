#pragma once
// A stored session as the per-session analysis takes it (analysis/session_analysis.h). db/ reads
// the positions one sequence at a time (db::forEachReplaySequence); the stored campaign, parsed
// again against the bench and expanded into its plan, labels them: each position's role
// (measurement or reference revisit), each sequence's analysis tag, procedure type and planned
// measurement count. The bench gives the geometry, the truth where it is known (a simulated
// sensor) and the photometry for the Cramér-Rao bound. docs/store.md, "Session records".

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "acquisition/bench_config.h"
#include "analysis/random_error_bound.h"
#include "analysis/result.h"
#include "analysis/session_analysis.h"
#include "db/records.h"
#include "db/store.h"
#include "devices/star_simulator.h"

namespace sb::acq {

// The simulated sensor's photometry for a star of `magnitude` (as the sensor sees it) in `band`, from
// the parameters it renders with: the program passes devices::sim::onAxisPhotometry (the
// simulators' photometric chain), so that acquisition needs no simulator code.
using SensorPhotometryModel = std::function<Result<analysis::PhotometricParams>(
    const devices::sim::SensorSimParams& params, double magnitude, const devices::SpectralBand& band)>;

struct StoredSessionRecords {
  analysis::SessionRecords records;
  // Sequence ordinal -> its row id, for storing results per sequence (db::ScurvePointRow).
  std::map<std::int64_t, db::SequenceId> sequenceIds;
  // false: the stored campaign no longer parses or expands with this version, and the records
  // are labelled as before procedure tags existed (see readStoredSessionRecords).
  bool labelledFromCampaign = true;
  // One sentence for each thing that could not be read as usual (the campaign fallback, no
  // photometry and why); empty for an ordinary session.
  std::vector<std::string> notes;
};

// Reads session `session` of `store` and labels it with the stored campaign parsed against
// `bench` (the bench the session was recorded with, as the caller resolves the stored bench
// text). Errors: the session's (NotFound), the store's, and a bench whose geometry cannot be
// built. A campaign that no longer parses or expands is not an error: the sequences are then
// tagged from their stored scanned axis (outer / inner: scurve, else random_error), every
// position is a measurement, a sequence's planned count is what it stored, there is no
// photometry, and a note says so.
// Photometry for the bound: a simulated sensor's own (simulatedSensorPhotometry() for the stored
// campaign's star); a real sensor's from the bench's [sensor.photometry] and the session's MEAN
// grey sum over the samples of every measurement position of its random-error and grid sequences
// (dataSheetPhotometry()). Without it, records.photometryMissing and a note say why.
Result<StoredSessionRecords> readStoredSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                      const BenchConfig& bench,
                                                      const SensorPhotometryModel& sensorPhotometry);
// The same read a sequence at a time, for an analysis that never holds the whole session
// (analysis::SessionAnalyser): onFacts once with the session's facts (the records without
// sequences: geometry, truth, photometry), then onSequence for each sequence in ordinal order with
// its row id, labelled and timed as readStoredSessionRecords labels them. The facts come first, so
// what they need of all the positions is read before: the time origin (one query of the store),
// and, only where needed, in a first pass over the session the star's measured signal (a real
// sensor's data sheet) and the reference revisits (options.referenceRevisits, for the drift
// correction). Errors: readStoredSessionRecords', and the first a handler returns.
struct StoredSessionFacts {
  analysis::SessionRecords records;  // without sequences
  // With options.referenceRevisits: every reference position, in sequence and position order.
  std::vector<analysis::PositionRecord> referenceRevisits;
};
struct SessionStreamOptions {
  bool referenceRevisits = false;
};
struct StreamedSession {
  bool labelledFromCampaign = true;  // as StoredSessionRecords'
  std::vector<std::string> notes;
};
using SequenceHandler = std::function<Status(analysis::SequenceRecord&& sequence, db::SequenceId id)>;
Result<StreamedSession> streamStoredSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                   const BenchConfig& bench,
                                                   const SensorPhotometryModel& sensorPhotometry,
                                                   const SessionStreamOptions& options,
                                                   const std::function<Status(StoredSessionFacts&&)>& onFacts,
                                                   const SequenceHandler& onSequence);
// The records alone.
Result<analysis::SessionRecords> readSessionRecords(const db::SessionReader& store, db::SessionId session,
                                                    const BenchConfig& bench,
                                                    const SensorPhotometryModel& sensorPhotometry);

// A real sensor's photometry: the bench file's [sensor.photometry] data sheet and the star's signal
// as the sensor measured it, meanSignalGrey = the mean over samples of the grey sum less
// background_mean_grey times the sample's pixel count. The grey sum is what the sensitive areas
// collected, so the signal on full pixels the bound takes is meanSignalGrey x gain / fill factor.
// InvalidArgument for a signal that is not positive (the message names the background) and for
// what analysis::PhotometricParams::validate() refuses.
Result<analysis::PhotometricParams> dataSheetPhotometry(const SensorDataSheet& sheet, double meanSignalGrey);

// The simulated sensor's photometry for a star of `magnitude` in `band` over the bench's
// exposure, on axis (devices::sim::onAxisPhotometry says what it holds): `sensorPhotometry` on the
// parameters the bench's simulated sensor renders with, the simulated star simulator's calibration
// offset added to the magnitude. InvalidArgument without a sensorPhotometry model.
Result<analysis::PhotometricParams> simulatedSensorPhotometry(const BenchConfig& bench, double magnitude,
                                                              const devices::SpectralBand& band,
                                                              const SensorPhotometryModel& sensorPhotometry);

}  // namespace sb::acq
