#include "archive_pg.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstdlib>

#include "db/archive.h"

namespace sb::db::pg {

std::int64_t Rows::integer(int row, int column) const {
  const char* text = PQgetvalue(result_.get(), row, column);
  std::int64_t value = 0;
  std::from_chars(text, text + PQgetlength(result_.get(), row, column), value);
  return value;
}

double Rows::real(int row, int column) const {
  const std::string text = PQgetvalue(result_.get(), row, column);
  if (text == "Infinity") return HUGE_VAL;
  if (text == "-Infinity") return -HUGE_VAL;
  if (text == "NaN") return std::nan("");
  double value = 0.0;
  std::from_chars(text.data(), text.data() + text.size(), value);
  return value;
}

std::optional<std::int64_t> Rows::optionalInteger(int row, int column) const {
  if (isNull(row, column)) return std::nullopt;
  return integer(row, column);
}
std::optional<double> Rows::optionalReal(int row, int column) const {
  if (isNull(row, column)) return std::nullopt;
  return real(row, column);
}
std::optional<std::string> Rows::optionalText(int row, int column) const {
  if (isNull(row, column)) return std::nullopt;
  return text(row, column);
}

Result<Connection> Connection::connect(const std::string& url, int connectTimeoutS) {
  Connection c;
  c.name_ = archive::redactUrl(url);
  c.secret_ = archive::urlPassword(url);
  // The URL comes last: a connect_timeout of its own overrides ours (libpq keeps the last value).
  const std::string timeout = std::to_string(connectTimeoutS);
  const bool ownTimeout = connectTimeoutS > 0 && std::getenv("PGCONNECT_TIMEOUT") == nullptr;
  std::vector<const char*> keywords{"dbname", nullptr};
  std::vector<const char*> values{url.c_str(), nullptr};
  if (ownTimeout) {
    keywords.insert(keywords.begin(), "connect_timeout");
    values.insert(values.begin(), timeout.c_str());
  }
  c.handle_.reset(PQconnectdbParams(keywords.data(), values.data(), 1));
  if (!c.handle_) return fail(Errc::Disconnected, fmt::format("{}: cannot connect: out of memory", c.name_));
  if (PQstatus(c.handle_.get()) != CONNECTION_OK) {
    Error e = c.error("cannot connect", PQerrorMessage(c.handle_.get()), Errc::Disconnected);
    return tl::unexpected(e);
  }
  // float8 as shortest round-trip text: every REAL comes back with the bits it was sent with.
  if (auto status = c.exec("SET extra_float_digits = 3"); !status) return tl::unexpected(status.error());
  if (auto status = c.exec("SET client_min_messages = warning"); !status)
    return tl::unexpected(status.error());
  return c;
}

Error Connection::error(std::string_view what, const char* serverMessage, Errc code) const {
  std::string message = serverMessage != nullptr ? serverMessage : "";
  while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
  for (std::size_t at; !secret_.empty() && (at = message.find(secret_)) != std::string::npos;)
    message.replace(at, secret_.size(), "***");
  for (char& ch : message) {
    if (ch == '\n' || ch == '\t') ch = ' ';
  }
  // A connection that died in the middle is the server gone, not a refusal.
  if (handle_ && PQstatus(handle_.get()) == CONNECTION_BAD) code = Errc::Disconnected;
  return Error{code, fmt::format("{}: {}: {}", name_, what, message)};
}

Status Connection::exec(const char* sql) {
  std::unique_ptr<PGresult, ResultClearer> result(PQexec(handle_.get(), sql));
  const ExecStatusType status = PQresultStatus(result.get());
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    return tl::unexpected(error(std::string_view(sql).substr(0, 60), PQerrorMessage(handle_.get())));
  }
  return {};
}

Result<Rows> Connection::query(std::string_view sql, const std::vector<Param>& params) {
  std::vector<const char*> values;
  values.reserve(params.size());
  for (const Param& p : params) values.push_back(p ? p->c_str() : nullptr);
  const std::string text(sql);
  PGresult* result = PQexecParams(handle_.get(), text.c_str(), static_cast<int>(params.size()), nullptr,
                                  values.data(), nullptr, nullptr, 0);
  Rows rows(result);
  const ExecStatusType status = PQresultStatus(result);
  if (status != PGRES_COMMAND_OK && status != PGRES_TUPLES_OK) {
    return tl::unexpected(error(text.substr(0, 60), PQerrorMessage(handle_.get())));
  }
  return rows;
}

Status Connection::copyIn(std::string_view copySql, std::string_view data) {
  const std::string text(copySql);
  {
    std::unique_ptr<PGresult, ResultClearer> result(PQexec(handle_.get(), text.c_str()));
    if (PQresultStatus(result.get()) != PGRES_COPY_IN) {
      return tl::unexpected(error(text.substr(0, 60), PQerrorMessage(handle_.get())));
    }
  }
  constexpr std::size_t kChunk = 1 << 20;
  for (std::size_t at = 0; at < data.size(); at += kChunk) {
    const std::size_t n = std::min(kChunk, data.size() - at);
    if (PQputCopyData(handle_.get(), data.data() + at, static_cast<int>(n)) != 1) {
      return tl::unexpected(error(text.substr(0, 60), PQerrorMessage(handle_.get())));
    }
  }
  if (PQputCopyEnd(handle_.get(), nullptr) != 1) {
    return tl::unexpected(error(text.substr(0, 60), PQerrorMessage(handle_.get())));
  }
  Status status;
  while (PGresult* r = PQgetResult(handle_.get())) {
    std::unique_ptr<PGresult, ResultClearer> result(r);
    if (PQresultStatus(r) != PGRES_COMMAND_OK && status) {
      status = tl::unexpected(error(text.substr(0, 60), PQresultErrorMessage(r)));
    }
  }
  return status;
}

Result<Transaction> Transaction::begin(Connection& connection, const char* beginSql) {
  if (auto status = connection.exec(beginSql); !status) return tl::unexpected(status.error());
  return Transaction(connection);
}

Transaction::~Transaction() {
  if (connection_ != nullptr) (void)connection_->exec("ROLLBACK");
}

Status Transaction::commit() {
  Connection* c = connection_;
  connection_ = nullptr;
  return c->exec("COMMIT");
}

void appendCopyText(std::string& line, std::string_view text) {
  for (const char ch : text) {
    switch (ch) {
      case '\\':
        line += "\\\\";
        break;
      case '\t':
        line += "\\t";
        break;
      case '\n':
        line += "\\n";
        break;
      case '\r':
        line += "\\r";
        break;
      default:
        line += ch;
    }
  }
}

std::string realText(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "Infinity" : "-Infinity";
  return fmt::format("{}", value);  // shortest text that reads back as the same double
}

}  // namespace sb::db::pg
