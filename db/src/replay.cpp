#include "db/replay.h"

#include <algorithm>

namespace sb::db {

Status forEachReplaySequence(const SessionReader& store, SessionId session,
                             const std::function<Status(ReplaySequence&&)>& onSequence) {
  if (auto found = store.checkSession(session); !found) return found;
  return store.forEachSequence(session, [&](SequenceSummary&& summary) -> Status {
    ReplaySequence sequence;
    sequence.ordinal = summary.sequence.info.ordinal;
    sequence.sequenceId = summary.sequence.id;
    sequence.procedureName = std::move(summary.sequence.info.procedureName);
    sequence.scannedAxis = std::move(summary.sequence.info.scannedAxis);
    sequence.parametersJson = std::move(summary.sequence.info.parametersJson);
    sequence.points.reserve(summary.positions.size());
    for (const PositionSummary& position : summary.positions) {
      const PositionRecord& p = position.position.record;
      const bool complete = p.status == PositionStatus::Complete;
      sequence.points.push_back(ReplayPoint{p.ordinal, p.commandedOuterDeg, p.commandedInnerDeg,
                                            p.startedHostNs, complete,
                                            complete ? position.stats : SampleStats{}, position.position.id});
    }
    return onSequence(std::move(sequence));
  });
}

Result<std::vector<ReplaySequence>> replay(const SessionReader& store, SessionId session) {
  std::vector<ReplaySequence> result;
  auto status = forEachReplaySequence(store, session, [&](ReplaySequence&& sequence) -> Status {
    std::erase_if(sequence.points, [](const ReplayPoint& p) { return !p.complete; });
    result.push_back(std::move(sequence));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return result;
}

}  // namespace sb::db
