#pragma once
// How both schemas migrate, the session store's SQLite file (schema.cpp) and the PostgreSQL
// archive (archive_schema.cpp): the numbered migrations in order, each in a transaction of its
// own that reads the version under the write lock (another process may have migrated
// meanwhile), skips a migration already there, and commits its SQL with the new version.

#include <span>

#include "analysis/result.h"

namespace sb::db {

struct Migration {
  int toVersion;
  const char* sql;
};

// beginLocked() -> Result<L>: begins the transaction and takes the lock; L has `transaction` (with
// commit()) and `version`, read under the lock. apply(migration, L&) -> Status: runs the
// migration's SQL and records its version, uncommitted. A skipped migration's transaction is
// rolled back unused.
template <class BeginLocked, class Apply>
Status runMigrations(std::span<const Migration> migrations, BeginLocked&& beginLocked, Apply&& apply) {
  for (const Migration& migration : migrations) {
    auto locked = beginLocked();
    if (!locked) return tl::unexpected(locked.error());
    if (locked->version >= migration.toVersion) continue;
    if (auto status = apply(migration, *locked); !status) return status;
    if (auto status = locked->transaction.commit(); !status) return status;
  }
  return {};
}

}  // namespace sb::db
