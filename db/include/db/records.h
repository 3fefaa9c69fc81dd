#pragma once
// The store's plain record types. db/ does not depend on devices/: acquisition converts its
// frames and reports into these. Units are in the names; host times are nanoseconds on the host
// clock the runner uses, sensor times microseconds on the sensor's clock.

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"

namespace sb::db {

using SessionId = std::int64_t;   // 1, 2, ... in the order sessions were created
using SequenceId = std::int64_t;  // row id of a sequence (unique in the file)
using PositionId = std::int64_t;  // row id of a position (unique in the file)

// Interrupted: stopped by a signal (SIGINT / SIGTERM), or its writer died (kill -9, a crash);
// resumable. Aborted: stopped by the fault policy.
enum class SessionStatus { Running, Completed, Aborted, Failed, Paused, Interrupted };
enum class PositionStatus { Complete, Failed };
enum class Severity { Info, Warning, Error };
// What the runner did about an event. None: nothing to do (informational).
enum class EventAction { None, Retried, Repeated, Paused, Ignored, Aborted };

std::string_view toString(SessionStatus status) noexcept;
std::string_view toString(PositionStatus status) noexcept;
std::string_view toString(Severity severity) noexcept;
std::string_view toString(EventAction action) noexcept;
Result<SessionStatus> parseSessionStatus(std::string_view text);
Result<PositionStatus> parsePositionStatus(std::string_view text);
Result<Severity> parseSeverity(std::string_view text);
Result<EventAction> parseEventAction(std::string_view text);

// How adaptive settling ended at a position: the drift test passed (settled), the cap came first
// and the position was measured anyway (capped, a flag on the data), or no per-frame noise was
// known yet (the run's first position: it waits the cap, then becomes the noise estimate).
enum class SettleOutcome { Settled, Capped, NoNoiseEstimate };
std::string_view toString(SettleOutcome outcome) noexcept;  // "settled", "capped", "no_noise_estimate"
Result<SettleOutcome> parseSettleOutcome(std::string_view text);

// The sensor's identity as the bench file states it.
struct SensorIdentity {
  std::string model;
  std::string serial;
  double frameRateHz = 0.0;
  std::int64_t exposureUs = 0;
};

// What createSession() stores. The SHA-256 of both files is computed by the store.
struct SessionInfo {
  std::string campaignFileName;
  std::string campaignText;
  std::string benchFileName;
  std::string benchText;
  std::string softwareVersion;
  std::string turntableIdn;      // *IDN? reply
  std::string starSimulatorIdn;  // *IDN? reply
  SensorIdentity sensor;
  std::string operatorName;
  std::string notes;
  std::string startedUtc;  // ISO-8601 UTC; empty: the store uses the current time
  std::string benchName;   // [bench] name
  std::string host;        // the host that runs the session; empty: the store uses this host's name
};

// Who writes a session: one process at a time holds its lease (docs/store.md, "One writer").
struct SessionLease {
  std::int64_t pid = 0;
  std::string host;
  std::string startedUtc;    // when the lease was taken
  std::string processStart;  // the holder's start time in clock ticks since boot (PID reuse), or ""
};

struct SessionRecord {
  SessionId id = 0;
  // The session's identity in every store (schema 4): lowercase RFC 4122 text, version 4. Empty in
  // a file older than schema 4 opened read-only. info.benchName and info.host are '' for a session
  // upgraded from an older file (unknown).
  std::string uuid;
  SessionInfo info;
  std::string campaignSha256;
  std::string benchSha256;
  std::optional<std::string> endedUtc;  // set when the status becomes completed/aborted/failed
  // As read: a `running` session whose lease holder is gone (dead PID on this host, or no lease
  // at all) is reported Interrupted, with a reason naming the holder; the row still says running
  // until a writer claims the session (Store::claimSession).
  SessionStatus status = SessionStatus::Running;
  std::string statusReason;
  std::optional<SessionLease> lease;  // the lease row, if any
  bool writerGone = false;            // stored running, read as Interrupted (see above)
};

struct SequenceInfo {
  SessionId sessionId = 0;
  std::int64_t ordinal = 0;   // order within the session, 0-based, from the plan
  std::string procedureName;  // e.g. "scurve_outer"
  std::string scannedAxis;    // "outer" | "inner" | "both" | "none"
  std::string parametersJson = "{}";
};

struct SequenceRecord {
  SequenceId id = 0;
  SequenceInfo info;
};

struct PositionRecord {
  SequenceId sequenceId = 0;
  std::int64_t ordinal = 0;  // the plan index within the sequence
  double commandedOuterDeg = 0.0;
  double commandedInnerDeg = 0.0;
  std::optional<double> readbackOuterDeg;  // absent when the axis was not read back
  std::optional<double> readbackInnerDeg;
  std::optional<double> starMagnitude;  // star simulator state at the position, if read
  std::optional<std::int64_t> starBandLoNm;
  std::optional<std::int64_t> starBandHiNm;
  std::optional<std::int64_t> starStatusBits;
  std::int64_t settleTimeNs = 0;
  std::int64_t startedHostNs = 0;
  std::int64_t finishedHostNs = 0;
  PositionStatus status = PositionStatus::Complete;
  std::int64_t attempts = 1;
};

struct StoredPosition {
  PositionId id = 0;
  PositionRecord record;
};

// One centroid reading of the star the position is about.
struct SampleRecord {
  std::int64_t index = 0;  // 0-based within the position
  std::uint32_t frameCounter = 0;
  std::uint64_t sensorTimeUs = 0;
  std::int64_t hostTimeNs = 0;
  std::uint32_t exposureUs = 0;
  std::uint16_t sensorStatus = 0;
  std::uint32_t starCount = 0;  // stars in the frame's list
  double xPx = 0.0;
  double yPx = 0.0;
  std::uint32_t greySum = 0;
  std::uint16_t peak = 0;
  std::uint8_t pixelCount = 0;
  std::uint8_t flags = 0;
  friend bool operator==(const SampleRecord&, const SampleRecord&) = default;
};

struct WindowRecord {
  std::uint32_t frameCounter = 0;
  std::uint8_t starIndex = 0;
  std::uint16_t col0 = 0;
  std::uint16_t row0 = 0;
  std::uint8_t width = 0;
  std::uint8_t height = 0;
  std::vector<std::uint16_t> pixels;  // row by row, width * height; stored as u16 little endian
  friend bool operator==(const WindowRecord&, const WindowRecord&) = default;
};

struct HealthRecord {
  std::int64_t hostTimeNs = 0;
  std::uint64_t sensorTimeUs = 0;
  std::int16_t temperatureCentiC = 0;
  std::uint16_t status = 0;
  std::uint32_t framesDroppedOnBoard = 0;
  friend bool operator==(const HealthRecord&, const HealthRecord&) = default;
};

// A snapshot of one link's receive counters (cumulative since the link was opened).
struct LinkCountersRecord {
  std::int64_t hostTimeNs = 0;
  std::string linkName = "sensor";
  std::uint64_t bytesReceived = 0;
  std::uint64_t framesAccepted = 0;
  std::uint64_t starLists = 0;
  std::uint64_t starWindows = 0;
  std::uint64_t healthFrames = 0;
  std::uint64_t crcErrors = 0;
  std::uint64_t lengthOverBound = 0;
  std::uint64_t malformed = 0;
  std::uint64_t unknownType = 0;
  std::uint64_t incompleteDropped = 0;
  std::uint64_t resyncs = 0;
  std::uint64_t bytesDiscarded = 0;
  std::uint64_t reconnects = 0;
  friend bool operator==(const LinkCountersRecord&, const LinkCountersRecord&) = default;
};

struct ClockEstimateRecord {
  std::int64_t hostTimeNs = 0;
  double offsetNs = 0.0;
  double driftPpm = 0.0;
  std::uint64_t samples = 0;
  double residualStdNs = 0.0;
  bool valid = false;
  friend bool operator==(const ClockEstimateRecord&, const ClockEstimateRecord&) = default;
};

struct EventRecord {
  std::int64_t hostTimeNs = 0;
  Severity severity = Severity::Info;
  std::string kind;    // e.g. "timeout", "crc_error", "lost_star"
  std::string device;  // e.g. "turntable", "star_simulator", "sensor", "runner"
  std::string message;
  EventAction action = EventAction::None;
  friend bool operator==(const EventRecord&, const EventRecord&) = default;
};

struct StoredEvent {
  std::int64_t id = 0;
  std::optional<PositionId> positionId;
  EventRecord event;
};

struct AnalysisResultRecord {
  std::int64_t id = 0;
  std::optional<SequenceId> sequenceId;
  std::string kind;  // e.g. "sine_fit"
  std::string resultJson;
  std::string createdUtc;
};

using AnalysisRunId = std::int64_t;  // row id of an analysis run (unique in the file)

// One run of the per-session analysis (schema v3, docs/store.md "Analysis runs"): what it was
// given and what came out, so that a report needs nothing but the store.
struct AnalysisRunRecord {
  AnalysisRunId id = 0;     // set by the store (ignored by addAnalysisRun)
  SessionId sessionId = 0;  // likewise
  std::string createdUtc;   // ISO-8601 UTC; empty: the store uses the current time
  std::string softwareVersion;
  std::string optionsJson = "{}";
  std::string resultJson;
  int resultSchema = 1;     // the version of result_json's layout (>= 1)
  std::string modelSource;  // the model the run was compensated with (`--model FILE`); "" none
};

// One position of an analysed S-curve scan, along the scanned image axis.
struct ScurvePointRow {
  SequenceId sequenceId = 0;
  std::int64_t positionOrdinal = 0;
  double commandedDeg = 0.0;
  double truePx = 0.0;
  double trueSubPixel = 0.0;  // [0, 1)
  double measuredPx = 0.0;
  double errorPx = 0.0;  // measured - true
  double fittedPx = 0.0;
  double compensatedErrorPx = 0.0;
  std::optional<double> compensatedGivenModelErrorPx;  // compensated with the given model
  friend bool operator==(const ScurvePointRow&, const ScurvePointRow&) = default;
};

// One position of a calibrated grid: the calibration's residual and the single-star accuracy
// components, before compensation and (when it was computed) after.
struct GridPointRow {
  SequenceId sequenceId = 0;
  std::int64_t positionOrdinal = 0;
  double outerDeg = 0.0;
  double innerDeg = 0.0;
  double residualXPx = 0.0;
  double residualYPx = 0.0;
  double accuracyXArcsec = 0.0;
  double accuracyYArcsec = 0.0;
  std::optional<double> residualAfterXPx;
  std::optional<double> residualAfterYPx;
  std::optional<double> accuracyAfterXArcsec;
  std::optional<double> accuracyAfterYArcsec;
  friend bool operator==(const GridPointRow&, const GridPointRow&) = default;
};

// A run's points, each list by sequence id and position ordinal.
struct AnalysisRunPoints {
  std::vector<ScurvePointRow> scurve;
  std::vector<GridPointRow> grid;
};

// Everything measured at one position: the writer commits it in one transaction.
// The adaptive settle decision of one position (table position_settling, docs/store.md). Fixed
// settling stores none: the campaign's extra_settle_ms and settle_time_ns say it all.
struct SettleDecisionRecord {
  SettleOutcome outcome = SettleOutcome::Settled;
  std::int64_t framesLookedAt = 0;  // star lists read after in position, before the first sample
  std::int64_t waitedNs = 0;        // from in position (after the dwell) to the decision
  std::optional<double> statistic;  // the last drift test: |mean change| / per-frame noise, larger axis
  std::optional<double> noisePx;    // the per-frame noise the test judged against
  friend bool operator==(const SettleDecisionRecord&, const SettleDecisionRecord&) = default;
};

struct PositionBatch {
  PositionRecord position;
  std::optional<SettleDecisionRecord> settle;  // adaptive settling only
  std::vector<SampleRecord> samples;
  std::vector<WindowRecord> windows;
  std::vector<HealthRecord> health;
  std::vector<EventRecord> events;
  std::vector<LinkCountersRecord> linkCounters;
  std::vector<ClockEstimateRecord> clockEstimates;
};

// Records that belong to the session but to no position (between positions, at start or end).
struct SessionBatch {
  std::vector<HealthRecord> health;
  std::vector<EventRecord> events;
  std::vector<LinkCountersRecord> linkCounters;
  std::vector<ClockEstimateRecord> clockEstimates;
};

// Mean and sample standard deviation (n - 1) of a position's centroids. The live path and the
// replay both use summarize(), so they give the same numbers.
struct SampleStats {
  std::size_t count = 0;
  double meanXPx = 0.0;
  double meanYPx = 0.0;
  double stdXPx = 0.0;  // 0 when count < 2
  double stdYPx = 0.0;
};
SampleStats summarize(std::span<const SampleRecord> samples);

}  // namespace sb::db
