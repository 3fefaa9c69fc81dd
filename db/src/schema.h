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
// foreign keys and the busy timeout.
Result<sqlite::Connection> openConnection(const std::filesystem::path& path, OpenMode mode, Access access);

}  // namespace sb::db::schema
