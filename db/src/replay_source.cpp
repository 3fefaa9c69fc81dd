#include "db/replay_source.h"

#include <algorithm>
#include <tuple>

namespace sb::db {

Result<RecordedSession> readRecordedSession(const Store& store, SessionId session) {
  auto record = store.session(session);
  if (!record) return tl::unexpected(record.error());
  auto sequences = store.sequences(session);
  if (!sequences) return tl::unexpected(sequences.error());
  RecordedSession out;
  out.session = std::move(*record);
  for (const SequenceSummary& sequence : *sequences) {
    for (const PositionSummary& position : sequence.positions) {
      const StoredPosition& stored = position.position;
      if (stored.record.status != PositionStatus::Complete) {
        ++out.failedPositions;
        continue;
      }
      out.positions.push_back(RecordedPosition{stored.id, sequence.sequence.info.ordinal,
                                               sequence.sequence.info.procedureName, stored.record});
    }
  }
  // Not by start time: a resumed session's runs may each start their host clock afresh.
  std::stable_sort(
      out.positions.begin(), out.positions.end(), [](const RecordedPosition& a, const RecordedPosition& b) {
        return std::tie(a.sequenceOrdinal, a.record.ordinal) < std::tie(b.sequenceOrdinal, b.record.ordinal);
      });
  return out;
}

Result<RecordedFrames> readRecordedFrames(const Store& store, PositionId position) {
  RecordedFrames out;
  auto samples = store.samples(position);
  if (!samples) return tl::unexpected(samples.error());
  out.samples = std::move(*samples);
  auto windows = store.windows(position);
  if (!windows) return tl::unexpected(windows.error());
  out.windows = std::move(*windows);
  auto health = store.health(position);
  if (!health) return tl::unexpected(health.error());
  out.health = std::move(*health);
  auto counters = store.lastLinkCounters(position);
  if (!counters) return tl::unexpected(counters.error());
  out.linkCounters = std::move(*counters);
  auto clock = store.lastClockEstimate(position);
  if (!clock) return tl::unexpected(clock.error());
  out.clockEstimate = *clock;
  return out;
}

}  // namespace sb::db
