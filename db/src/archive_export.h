#pragma once
// `export SESSION --csv DIR --db postgresql://...`: the archive's rows of a session written as the
// file's export writes them (db/csv_export.h), byte for byte.

#include <filesystem>
#include <vector>

#include "analysis/result.h"
#include "archive_pg.h"
#include "db/csv_export.h"
#include "db/records.h"

namespace sb::db::archive {

// `session`: the archive's session number. Refuses (Errc::NotFound) a session archived before the
// server's schema 2 whose file row ids have not been filled by a push since, naming the fix.
Result<std::vector<std::filesystem::path>> exportCsv(pg::Connection& connection, SessionId session,
                                                     const std::filesystem::path& directory,
                                                     const CsvExportOptions& options);

}  // namespace sb::db::archive
