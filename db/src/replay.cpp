#include "db/replay.h"

namespace sb::db {

Result<std::vector<ReplaySequence>> replay(const Store& store, SessionId session) {
  auto found = store.session(session);
  if (!found) return tl::unexpected(found.error());
  auto sequences = store.sequences(session);
  if (!sequences) return tl::unexpected(sequences.error());
  std::vector<ReplaySequence> result;
  result.reserve(sequences->size());
  for (SequenceSummary& summary : *sequences) {
    ReplaySequence sequence;
    sequence.ordinal = summary.sequence.info.ordinal;
    sequence.procedureName = std::move(summary.sequence.info.procedureName);
    sequence.scannedAxis = std::move(summary.sequence.info.scannedAxis);
    sequence.parametersJson = std::move(summary.sequence.info.parametersJson);
    for (const PositionSummary& position : summary.positions) {
      const PositionRecord& p = position.position.record;
      if (p.status != PositionStatus::Complete) continue;
      sequence.points.push_back(
          ReplayPoint{p.ordinal, p.commandedOuterDeg, p.commandedInnerDeg, position.stats});
    }
    result.push_back(std::move(sequence));
  }
  return result;
}

}  // namespace sb::db
