#pragma once
// A thin RAII layer over the SQLite C API, private to db/. Values only ever reach SQL through
// bound parameters of prepared statements; exec() is for fixed text (schema, pragmas, BEGIN).
//
// Threading: a Connection and its Statements belong to one thread at a time (SQLite is built
// serialized, but the store never shares a connection: the writer thread owns its own).

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "analysis/result.h"

namespace sb::db::sqlite {

struct ConnectionCloser {
  void operator()(sqlite3* handle) const noexcept { sqlite3_close_v2(handle); }
};
struct StatementFinalizer {
  void operator()(sqlite3_stmt* handle) const noexcept { sqlite3_finalize(handle); }
};

class Statement {
 public:
  Statement() = default;
  Statement(sqlite3_stmt* handle, std::string label);

  // Parameters are 1-based, as in SQLite. A failed bind is remembered and returned by the next
  // step(), so call sites can bind a row without checking every call.
  Statement& bindInt(int index, std::int64_t value);
  template <class T>
  requires std::is_integral_v<T> Statement& bind(int index, T value) {
    return bindInt(index, static_cast<std::int64_t>(value));
  }
  Statement& bind(int index, double value);
  Statement& bind(int index, std::string_view text);
  Statement& bindBlob(int index, std::span<const std::uint8_t> bytes);
  Statement& bindNull(int index);
  template <class T>
  Statement& bind(int index, const std::optional<T>& value) {
    return value ? bind(index, *value) : bindNull(index);
  }

  // true: a row is ready; false: done. Errors name the statement's label and SQLite's message.
  Result<bool> step();
  // The last step() failed because another connection held a lock SQLite would not wait for
  // (SQLITE_BUSY / SQLITE_LOCKED returned without the busy handler, as a journal-mode change does).
  bool lastStepWasBusy() const { return lastStepBusy_; }
  // Steps to completion (for INSERT/UPDATE/DELETE), then resets and clears the bindings.
  Status run();
  void reset();

  std::int64_t columnInt(int column) const;
  double columnDouble(int column) const;
  std::string columnText(int column) const;
  std::vector<std::uint8_t> columnBlob(int column) const;
  bool columnIsNull(int column) const;
  int columnType(int column) const;
  int columnCount() const;
  std::string columnName(int column) const;
  std::optional<std::int64_t> columnOptionalInt(int column) const;
  std::optional<double> columnOptionalDouble(int column) const;

 private:
  bool lastStepBusy_ = false;
  void checkBind(int rc, int index);

  std::unique_ptr<sqlite3_stmt, StatementFinalizer> handle_;
  std::string label_;
  std::optional<Error> bindError_;
};

class Connection {
 public:
  // flags: SQLITE_OPEN_*. SQLITE_OPEN_NOMUTEX (no mutex around every call) only where the
  // connection is known to stay with one thread at a time: the SessionWriter's.
  // The busy timeout is set on the handle before any statement runs, so that even the first
  // read of a file another process is creating or migrating waits instead of failing at once.
  // `name` is what messages call the file (the path, also when `path` is a file: URI).
  static Result<Connection> open(const std::string& path, int flags, int busyTimeoutMs,
                                 const std::string& name = {});

  sqlite3* get() const { return handle_.get(); }
  const std::string& path() const { return path_; }

  // Runs fixed SQL text (no values). Never pass text built from data.
  Status exec(const char* sql);
  Result<Statement> prepare(std::string_view sql);
  std::int64_t lastInsertRowId() const;
  // Rows inserted, updated or deleted by the last INSERT / UPDATE / DELETE that finished.
  std::int64_t changes() const;
  // "<path>: <what>: <sqlite message>" as a Storage error.
  Error error(std::string_view what) const;

 private:
  std::unique_ptr<sqlite3, ConnectionCloser> handle_;
  std::string path_;
};

// Rolls back on destruction unless commit() succeeded. BEGIN IMMEDIATE for writers so that a
// busy database shows up at BEGIN (after the busy timeout) rather than half way through.
class Transaction {
 public:
  enum class Kind { Deferred, Immediate };
  static Result<Transaction> begin(Connection& connection, Kind kind);
  Transaction(Transaction&& other) noexcept;
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  ~Transaction();
  Status commit();

 private:
  explicit Transaction(Connection& connection) : connection_(&connection) {}
  Connection* connection_ = nullptr;
};

}  // namespace sb::db::sqlite
