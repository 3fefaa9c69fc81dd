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

struct CsvExportOptions {
  // Write into a directory that already holds files, replacing CSV files of the same names.
  // Even then a symbolic link (or a hard-linked file) in the directory is refused, never followed.
  bool overwrite = false;
};

// Creates `directory` if needed and writes sessions.csv, sequences.csv, positions.csv,
// samples.csv, raw_windows.csv, health_frames.csv, link_counters.csv, clock_estimates.csv,
// events.csv, analysis_results.csv and, from schema v3, analysis_runs.csv,
// analysis_scurve_points.csv and analysis_grid_points.csv. Returns the files written. Without `overwrite` a
// directory that is not empty is refused (Errc::InvalidArgument) and every file is created new
// (O_EXCL); files are opened through WriteFile (db/safe_file.h), so no symbolic link is followed.
Result<std::vector<std::filesystem::path>> exportCsv(const Store& store, SessionId session,
                                                     const std::filesystem::path& directory,
                                                     const CsvExportOptions& options);
inline Result<std::vector<std::filesystem::path>> exportCsv(const Store& store, SessionId session,
                                                            const std::filesystem::path& directory) {
  return exportCsv(store, session, directory, CsvExportOptions{});
}

}  // namespace sb::db
