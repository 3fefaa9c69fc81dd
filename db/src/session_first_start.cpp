// Store::firstPositionStartNs, apart from store.cpp: one query, so that a streamed analysis has its
// time origin without reading the session twice.

#include "db/store.h"
#include "sqlite.h"
#include "store_internal.h"

namespace sb::db {

Result<std::optional<std::int64_t>> Store::firstPositionStartNs(SessionId session) const {
  if (auto found = checkSession(session); !found) return tl::unexpected(found.error());
  auto statement = connection().prepare(
      "SELECT MIN(p.started_host_ns) FROM positions p JOIN sequences q ON p.sequence_id = q.id "
      "WHERE q.session_id = ?1");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, session);
  std::optional<std::int64_t> first;
  auto status = detail::forEachRow(*statement, [&](const sqlite::Statement& row) -> Status {
    first = row.columnOptionalInt(0);
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return first;
}

}  // namespace sb::db
