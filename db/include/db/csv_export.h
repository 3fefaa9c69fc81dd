#pragma once
// CSV export of one session: one file per table, only that session's rows, a header row with
// the column names of docs/store.md, RFC 4180 quoting (CRLF line ends, fields with a comma,
// quote or line break quoted, quotes doubled). Reals are written in the shortest form that reads
// back to the same double. raw_windows.csv writes the pixels as space-separated decimal values.

#include <filesystem>
#include <vector>

#include "analysis/result.h"
#include "db/records.h"
#include "db/store.h"

namespace sb::db {

// Creates `directory` if needed and writes sessions.csv, sequences.csv, positions.csv,
// samples.csv, raw_windows.csv, health_frames.csv, link_counters.csv, clock_estimates.csv,
// events.csv and analysis_results.csv. Returns the files written.
Result<std::vector<std::filesystem::path>> exportCsv(const Store& store, SessionId session,
                                                     const std::filesystem::path& directory);

}  // namespace sb::db
