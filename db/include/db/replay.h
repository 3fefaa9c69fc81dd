#pragma once
// Replay of a stored session as the plain data the analysis takes: per sequence, the commanded
// angles and the centroid statistics of every complete position (failed positions are left
// out). Statistics come from summarize() over the stored samples, the function the live path
// uses, so a replay gives the numbers the live run gave.

#include <cstdint>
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
  SampleStats stats;
};

struct ReplaySequence {
  std::int64_t ordinal = 0;
  std::string procedureName;
  std::string scannedAxis;
  std::string parametersJson;
  std::vector<ReplayPoint> points;  // by position ordinal
};

Result<std::vector<ReplaySequence>> replay(const Store& store, SessionId session);

}  // namespace sb::db
