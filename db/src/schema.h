#pragma once
// The schema's ordered migrations and the one place that opens a connection with the store's
// pragmas. Private to db/.

#include <filesystem>

#include "analysis/result.h"
#include "db/store.h"
#include "sqlite.h"

namespace sb::db::schema {

enum class Access { ReadWrite, ReadOnly };

// Opens `path`, checks that it is an SQLite file holding a starbench store (or is new), refuses a
// newer schema and migrates an older one (ReadWrite only), and sets WAL, synchronous=NORMAL,
// foreign keys and the busy timeout (the last before the first statement). ReadOnly opens an older
// schema as it is (the readers know every version) and, where SQLite cannot create the -shm and
// -wal files (a read-only directory), falls back to an immutable open. ReadWrite refuses a file or
// directory it cannot write with a message saying which. `extraFlags` (SQLITE_OPEN_*) go to
// sqlite3_open_v2 as well: SQLITE_OPEN_NOMUTEX for a connection only ever used by one thread.
Result<sqlite::Connection> openConnection(const std::filesystem::path& path, OpenMode mode, Access access,
                                          int extraFlags = 0);

// PRAGMA user_version of an open store.
Result<int> schemaVersion(sqlite::Connection& connection);

}  // namespace sb::db::schema
