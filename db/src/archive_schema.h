#pragma once
// The archive's server schema: its migrations and the column lists push and the reader share.
// Private to db/.

#include "archive_pg.h"
#include "db/archive.h"

namespace sb::db::archive::schema {

// Creates or upgrades the schema on `connection` (see archive.h init()).
Result<InitReport> migrate(pg::Connection& connection);
// The server schema's version, 0 when it has none; refuses one newer than this program's.
Result<int> version(pg::Connection& connection);

}  // namespace sb::db::archive::schema
