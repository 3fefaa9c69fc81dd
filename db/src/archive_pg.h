#pragma once
// A thin RAII layer over libpq, private to db/ (the archive). Values reach SQL only as parameters
// of PQexecParams (text format) or as COPY data; exec() is for fixed text. Every message names the
// server by its redacted URL (archive_url: a password never appears).
//
// Threading: one Connection per thread, as libpq requires.

#include <libpq-fe.h>

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"

namespace sb::db::pg {

struct ResultClearer {
  void operator()(PGresult* r) const noexcept { PQclear(r); }
};
struct ConnectionCloser {
  void operator()(PGconn* c) const noexcept { PQfinish(c); }
};

// The rows of one query, text format.
class Rows {
 public:
  explicit Rows(PGresult* result) : result_(result) {}
  int size() const { return PQntuples(result_.get()); }
  bool isNull(int row, int column) const { return PQgetisnull(result_.get(), row, column) != 0; }
  std::string text(int row, int column) const { return PQgetvalue(result_.get(), row, column); }
  std::int64_t integer(int row, int column) const;
  // Exact: the server sends float8 as its shortest round-trip text (extra_float_digits = 3).
  double real(int row, int column) const;
  std::optional<std::int64_t> optionalInteger(int row, int column) const;
  std::optional<double> optionalReal(int row, int column) const;
  std::optional<std::string> optionalText(int row, int column) const;
  int columnCount() const { return PQnfields(result_.get()); }
  const char* columnName(int column) const { return PQfname(result_.get(), column); }
  Oid columnType(int column) const { return PQftype(result_.get(), column); }

 private:
  std::unique_ptr<PGresult, ResultClearer> result_;
};

using Param = std::optional<std::string>;  // nullopt: SQL NULL

class Connection {
 public:
  // `url`: a libpq connection URI or keyword string (its password, if any, comes only from there,
  // PGPASSWORD, .pgpass or a service file). Errc::Disconnected when the server cannot be reached.
  // connectTimeoutS > 0: libpq's connect_timeout, unless the URL or PGCONNECT_TIMEOUT gives one.
  static Result<Connection> connect(const std::string& url, int connectTimeoutS = 0);

  const std::string& name() const { return name_; }  // the redacted URL
  PGconn* get() const { return handle_.get(); }

  Status exec(const char* sql);
  Result<Rows> query(std::string_view sql, const std::vector<Param>& params = {});
  // COPY ... FROM STDIN (text format) with `data`, whole lines.
  Status copyIn(std::string_view copySql, std::string_view data);
  // An error naming the server, what was being done and the server's message, the password scrubbed.
  Error error(std::string_view what, const char* serverMessage, Errc code = Errc::Storage) const;

 private:
  std::unique_ptr<PGconn, ConnectionCloser> handle_;
  std::string name_;
  std::string secret_;  // the URL's password, if it has one: scrubbed from every message
};

// Rolls back on destruction unless commit() succeeded.
class Transaction {
 public:
  static Result<Transaction> begin(Connection& connection, const char* beginSql = "BEGIN");
  Transaction(Transaction&& other) noexcept : connection_(other.connection_) { other.connection_ = nullptr; }
  Transaction& operator=(Transaction&&) = delete;
  Transaction(const Transaction&) = delete;
  ~Transaction();
  Status commit();

 private:
  explicit Transaction(Connection& connection) : connection_(&connection) {}
  Connection* connection_ = nullptr;
};

// COPY text format: one value, escaped (backslash, tab, newline, carriage return).
void appendCopyText(std::string& line, std::string_view text);
// A double as its shortest round-trip text (the same bits back), or Infinity / -Infinity / NaN.
std::string realText(double value);

}  // namespace sb::db::pg
