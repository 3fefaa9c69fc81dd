#include "sqlite.h"

#include <fmt/format.h>

namespace sb::db::sqlite {

Statement::Statement(sqlite3_stmt* handle, std::string label) : handle_(handle), label_(std::move(label)) {}

void Statement::checkBind(int rc, int index) {
  if (rc != SQLITE_OK && !bindError_) {
    sqlite3* db = sqlite3_db_handle(handle_.get());
    bindError_ = Error{Errc::Storage,
                       fmt::format("{}: cannot bind parameter {}: {}", label_, index, sqlite3_errmsg(db))};
  }
}

Statement& Statement::bindInt(int index, std::int64_t value) {
  checkBind(sqlite3_bind_int64(handle_.get(), index, value), index);
  return *this;
}
Statement& Statement::bind(int index, double value) {
  checkBind(sqlite3_bind_double(handle_.get(), index, value), index);
  return *this;
}
Statement& Statement::bind(int index, std::string_view text) {
  checkBind(
      sqlite3_bind_text64(handle_.get(), index, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8),
      index);
  return *this;
}
Statement& Statement::bindBlob(int index, std::span<const std::uint8_t> bytes) {
  // A zero-length blob must still be a blob, not NULL: SQLite treats a null pointer as NULL.
  static const std::uint8_t kEmpty = 0;
  const void* data = bytes.empty() ? &kEmpty : bytes.data();
  checkBind(sqlite3_bind_blob64(handle_.get(), index, data, bytes.size(), SQLITE_TRANSIENT), index);
  return *this;
}
Statement& Statement::bindNull(int index) {
  checkBind(sqlite3_bind_null(handle_.get(), index), index);
  return *this;
}

Result<bool> Statement::step() {
  if (bindError_) {
    Error error = *bindError_;
    bindError_.reset();
    reset();
    return tl::unexpected(error);
  }
  const int rc = sqlite3_step(handle_.get());
  lastStepBusy_ = (rc & 0xff) == SQLITE_BUSY || (rc & 0xff) == SQLITE_LOCKED;
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  sqlite3* db = sqlite3_db_handle(handle_.get());
  std::string message = fmt::format("{}: {}", label_, sqlite3_errmsg(db));
  sqlite3_reset(handle_.get());
  return fail(Errc::Storage, std::move(message));
}

Status Statement::run() {
  for (;;) {
    auto row = step();
    if (!row) return tl::unexpected(row.error());
    if (!*row) break;
  }
  reset();
  return {};
}

void Statement::reset() {
  sqlite3_reset(handle_.get());
  sqlite3_clear_bindings(handle_.get());
}

std::int64_t Statement::columnInt(int column) const {
  return sqlite3_column_int64(handle_.get(), column);
}
double Statement::columnDouble(int column) const {
  return sqlite3_column_double(handle_.get(), column);
}
std::string Statement::columnText(int column) const {
  const auto* text = sqlite3_column_text(handle_.get(), column);
  const int bytes = sqlite3_column_bytes(handle_.get(), column);
  if (text == nullptr) return {};
  return std::string(reinterpret_cast<const char*>(text), static_cast<std::size_t>(bytes));
}
std::vector<std::uint8_t> Statement::columnBlob(int column) const {
  const auto* data = static_cast<const std::uint8_t*>(sqlite3_column_blob(handle_.get(), column));
  const int bytes = sqlite3_column_bytes(handle_.get(), column);
  if (data == nullptr || bytes <= 0) return {};
  return std::vector<std::uint8_t>(data, data + bytes);
}
bool Statement::columnIsNull(int column) const {
  return sqlite3_column_type(handle_.get(), column) == SQLITE_NULL;
}
int Statement::columnType(int column) const {
  return sqlite3_column_type(handle_.get(), column);
}
int Statement::columnCount() const {
  return sqlite3_column_count(handle_.get());
}
std::string Statement::columnName(int column) const {
  const char* name = sqlite3_column_name(handle_.get(), column);
  return name != nullptr ? std::string(name) : std::string();
}
std::optional<std::int64_t> Statement::columnOptionalInt(int column) const {
  if (columnIsNull(column)) return std::nullopt;
  return columnInt(column);
}
std::optional<double> Statement::columnOptionalDouble(int column) const {
  if (columnIsNull(column)) return std::nullopt;
  return columnDouble(column);
}

Result<Connection> Connection::open(const std::string& path, int flags, int busyTimeoutMs,
                                    const std::string& name) {
  sqlite3* raw = nullptr;
  int rc = sqlite3_open_v2(path.c_str(), &raw, flags | SQLITE_OPEN_EXRESCODE, nullptr);
  Connection connection;
  connection.handle_.reset(raw);  // sqlite3_open_v2 may hand back a handle even on failure
  connection.path_ = name.empty() ? path : name;
  if (rc == SQLITE_OK) rc = sqlite3_busy_timeout(raw, busyTimeoutMs);
  if (rc != SQLITE_OK) {
    const int primary = rc & 0xff;
    const Errc code = primary == SQLITE_CANTOPEN   ? Errc::Io
                      : primary == SQLITE_READONLY ? Errc::Permission
                      : primary == SQLITE_PERM     ? Errc::Permission
                                                   : Errc::Storage;
    return fail(code, fmt::format("{}: cannot open: {}", connection.path_,
                                  raw != nullptr ? sqlite3_errmsg(raw) : sqlite3_errstr(rc)));
  }
  return connection;
}

Status Connection::exec(const char* sql) {
  char* message = nullptr;
  const int rc = sqlite3_exec(handle_.get(), sql, nullptr, nullptr, &message);
  if (rc != SQLITE_OK) {
    std::string text = message != nullptr ? message : sqlite3_errstr(rc);
    sqlite3_free(message);
    return fail(Errc::Storage, fmt::format("{}: {}", path_, text));
  }
  return {};
}

Result<Statement> Connection::prepare(std::string_view sql) {
  sqlite3_stmt* raw = nullptr;
  const int rc = sqlite3_prepare_v3(handle_.get(), sql.data(), static_cast<int>(sql.size()),
                                    SQLITE_PREPARE_PERSISTENT, &raw, nullptr);
  if (rc != SQLITE_OK) {
    sqlite3_finalize(raw);
    return tl::unexpected(error(fmt::format("cannot prepare \"{}\"", sql.substr(0, 60))));
  }
  return Statement(raw, fmt::format("{}: \"{}\"", path_, sql.substr(0, 60)));
}

std::int64_t Connection::lastInsertRowId() const {
  return sqlite3_last_insert_rowid(handle_.get());
}

std::int64_t Connection::changes() const {
  return sqlite3_changes64(handle_.get());
}

Error Connection::error(std::string_view what) const {
  return Error{Errc::Storage, fmt::format("{}: {}: {}", path_, what, sqlite3_errmsg(handle_.get()))};
}

Result<Transaction> Transaction::begin(Connection& connection, Kind kind) {
  auto status = connection.exec(kind == Kind::Immediate ? "BEGIN IMMEDIATE" : "BEGIN DEFERRED");
  if (!status) return tl::unexpected(status.error());
  return Transaction(connection);
}

Transaction::Transaction(Transaction&& other) noexcept : connection_(other.connection_) {
  other.connection_ = nullptr;
}

Transaction::~Transaction() {
  if (connection_ != nullptr && sqlite3_get_autocommit(connection_->get()) == 0) {
    (void)connection_->exec("ROLLBACK");
  }
}

Status Transaction::commit() {
  if (connection_ == nullptr) return fail(Errc::Storage, "commit of a finished transaction");
  auto status = connection_->exec("COMMIT");
  if (!status) return status;  // the destructor rolls back what is left
  connection_ = nullptr;
  return {};
}

}  // namespace sb::db::sqlite
