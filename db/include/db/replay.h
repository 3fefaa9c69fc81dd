#pragma once
// Replay of a stored session as the plain data the analysis takes: per sequence, the commanded
// angles, the start time and the centroid statistics of every stored position. Statistics come
// from summarize() over the stored samples, the function the live path uses, so a replay gives
// the numbers the live run gave.
//
// forEachReplaySequence() streams: one sequence's samples are read at a time, so memory is
// bounded by the largest sequence, not the session. replay() collects the same sequences and,
// as it always did, leaves failed positions out.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "db/records.h"
#include "db/store.h"

namespace sb::db {

struct ReplayPoint {
  std::int64_t positionOrdinal = 0;
  double commandedOuterDeg = 0.0;
  double commandedInnerDeg = 0.0;
  std::int64_t startedHostNs = 0;  // positions.started_host_ns: when the runner began the position
  // false: the position failed. Its stats are then empty (count 0) whatever samples it stored:
  // a failed position's samples are the partial ones of an attempt that did not validate.
  bool complete = true;
  SampleStats stats;
  PositionId positionId = 0;  // the row id: Store::samples() for what the stats do not carry
};

struct ReplaySequence {
  std::int64_t ordinal = 0;
  SequenceId sequenceId = 0;  // the row id, for results stored per sequence
  std::string procedureName;
  std::string scannedAxis;
  std::string parametersJson;
  std::vector<ReplayPoint> points;  // by position ordinal
};

// Calls onSequence for each sequence of the session in ordinal order, failed positions included.
// NotFound (checkSession()'s message) for a missing session; an error onSequence returns stops
// the walk and is returned. onSequence must not write through `store` (the walk is one read
// transaction).
Status forEachReplaySequence(const SessionReader& store, SessionId session,
                             const std::function<Status(ReplaySequence&&)>& onSequence);

// The whole session at once, complete positions only (failed ones left out).
Result<std::vector<ReplaySequence>> replay(const SessionReader& store, SessionId session);

}  // namespace sb::db
