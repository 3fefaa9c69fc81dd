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
// directory it cannot write with a message saying which.
Result<sqlite::Connection> openConnection(const std::filesystem::path& path, OpenMode mode, Access access);

// PRAGMA user_version of an open store.
Result<int> schemaVersion(sqlite::Connection& connection);

}  // namespace sb::db::schema
