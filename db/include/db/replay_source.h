#pragma once
// A stored session as a source of instrument answers (acquisition/replay_bench.h turns it into a
// bench): the positions it recorded in the order it measured them, and, loaded one position at a
// time, everything the sensor link delivered there that the store kept. db/ only reads: the
// instruments that answer from it implement devices' interfaces and live in acquisition/.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "db/records.h"
#include "db/store.h"

namespace sb::db {

// One stored position, without its frames.
struct RecordedPosition {
  PositionId id = 0;
  std::int64_t sequenceOrdinal = 0;
  std::string sequenceName;
  PositionRecord record;
};

// What the session recorded, complete positions only (a failed position has no frames to give), in
// the plan's order (sequence ordinal, then position ordinal): the order the runner measures them in.
struct RecordedSession {
  SessionRecord session;
  std::vector<RecordedPosition> positions;
  std::int64_t failedPositions = 0;  // stored as failed, left out of `positions`
};
// NotFound (checkSession()'s message) for a missing session.
Result<RecordedSession> readRecordedSession(const Store& store, SessionId session);

// What the sensor link delivered at one position, as stored.
struct RecordedFrames {
  std::vector<SampleRecord> samples;  // by index
  std::vector<WindowRecord> windows;
  std::vector<HealthRecord> health;  // by host time
  std::optional<LinkCountersRecord> linkCounters;
  std::optional<ClockEstimateRecord> clockEstimate;
};
Result<RecordedFrames> readRecordedFrames(const Store& store, PositionId position);

}  // namespace sb::db
