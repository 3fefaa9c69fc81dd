#pragma once
// Resuming a stored session: it must be the plan's (same sequences, same commanded angles).

#include <map>
#include <vector>

#include "acquisition/plan.h"
#include "analysis/result.h"
#include "db/records.h"
#include "db/store.h"

namespace sb::acq {

// The stored sequences of `session` matched against `plan`: plan sequence index -> row id.
// InvalidArgument naming the first sequence or position that is not the plan's.
Result<std::map<int, db::SequenceId>> storedSequenceIds(const Plan& plan, db::SessionId session,
                                                        const std::vector<db::SequenceSummary>& stored);

}  // namespace sb::acq
