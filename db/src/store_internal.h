#pragma once
// Helpers the Store's source files share (store.cpp, analysis_runs.cpp). Private to db/.

#include <fmt/format.h>

#include <cstdint>
#include <string_view>

#include "analysis/result.h"
#include "db/store.h"
#include "sqlite.h"

namespace sb::db::detail {

inline Status refuseReadOnly(const Store& store, std::string_view what) {
  if (!store.readOnly()) return {};
  return fail(Errc::Permission, fmt::format("{}: opened read-only: cannot {}", store.path(), what));
}

// Steps a prepared statement through all its rows, calling onRow for each.
template <class F>
Status forEachRow(sqlite::Statement& statement, F&& onRow) {
  for (;;) {
    auto row = statement.step();
    if (!row) return tl::unexpected(row.error());
    if (!*row) return {};
    if (auto status = onRow(statement); !status) return status;
  }
}

// Whether `sql` (one bound id) yields a row.
inline Result<bool> exists(sqlite::Connection& connection, std::string_view sql, std::int64_t id) {
  auto statement = connection.prepare(sql);
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, id);
  return statement->step();
}

// SQLite's own json_valid(), the function the tables' CHECK constraints use, so that a refusal
// here and a constraint failure can never disagree.
inline Result<bool> isValidJson(sqlite::Connection& connection, std::string_view text) {
  auto json = connection.prepare("SELECT json_valid(?1)");
  if (!json) return tl::unexpected(json.error());
  json->bind(1, text);
  auto row = json->step();
  if (!row) return tl::unexpected(row.error());
  return *row && json->columnInt(0) == 1;
}

}  // namespace sb::db::detail
