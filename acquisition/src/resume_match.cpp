#include "resume_match.h"

#include <fmt/format.h>

#include <cstdint>

namespace sb::acq {

Result<std::map<int, db::SequenceId>> storedSequenceIds(const Plan& plan, db::SessionId session,
                                                        const std::vector<db::SequenceSummary>& stored) {
  std::map<int, db::SequenceId> ids;
  // The stored session must be this plan's: same sequences, same commanded angles.
  for (const auto& s : stored) {
    const auto ordinal = s.sequence.info.ordinal;
    if (ordinal < 0 || ordinal >= static_cast<std::int64_t>(plan.sequences.size()) ||
        plan.sequences[ordinal].name != s.sequence.info.procedureName) {
      return fail(Errc::InvalidArgument,
                  fmt::format("resume: session {} was not made from this plan (its sequence {} is '{}')",
                              session, ordinal, s.sequence.info.procedureName));
    }
    const PlannedSequence& seq = plan.sequences[ordinal];
    for (const auto& ps : s.positions) {
      const auto& pr = ps.position.record;
      if (pr.ordinal < 0 || pr.ordinal >= static_cast<std::int64_t>(seq.positions.size()) ||
          seq.positions[pr.ordinal].outerDeg != pr.commandedOuterDeg ||
          seq.positions[pr.ordinal].innerDeg != pr.commandedInnerDeg) {
        return fail(Errc::InvalidArgument,
                    fmt::format("resume: session {} position {} of sequence '{}' does not match the plan",
                                session, pr.ordinal, seq.name));
      }
    }
    ids[seq.index] = s.sequence.id;
  }
  return ids;
}

}  // namespace sb::acq
