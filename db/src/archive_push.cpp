// `starbench archive push`: sessions of a store file into the archive (db/archive.h). One server
// transaction per session, read from one SQLite snapshot, under a server lock on the session's
// UUID (two pushes of one session take turns; of different sessions, run side by side).

#include <fmt/format.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <bit>
#include <cstdint>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "archive_pg.h"
#include "archive_schema.h"
#include "db/archive.h"
#include "db/link_counter_columns.h"
#include "db/store.h"
#include "schema.h"
#include "sqlite.h"
#include "store_internal.h"

namespace sb::db::archive {
namespace {

using sqlite::Statement;

// COPY sends are flushed past this size, so that a large session never sits whole in memory.
constexpr std::size_t kCopyFlushBytes = 8u << 20;

void appendSqliteValue(std::string& line, const Statement& row, int column) {
  switch (row.columnType(column)) {
    case SQLITE_NULL:
      line += "\\N";
      break;
    case SQLITE_INTEGER:
      line += fmt::format_int(row.columnInt(column)).c_str();
      break;
    case SQLITE_FLOAT:
      line += pg::realText(row.columnDouble(column));
      break;
    case SQLITE_BLOB: {
      line += "\\\\x";  // bytea hex, its backslash escaped for COPY
      for (const std::uint8_t b : row.columnBlob(column)) line += fmt::format("{:02x}", b);
      break;
    }
    default:
      pg::appendCopyText(line, row.columnText(column));
  }
}

// A column's binary COPY form (PostgreSQL's send format: big-endian integers, float8 as its IEEE
// bits, so a REAL arrives with the bits it has in the file).
enum class Wire : std::uint8_t { Int4, Int8, Float8 };

template <class T>
void appendBigEndian(std::string& out, T value) {
  for (int shift = 8 * (static_cast<int>(sizeof(T)) - 1); shift >= 0; shift -= 8)
    out += static_cast<char>((static_cast<std::uint64_t>(value) >> shift) & 0xffu);
}

// The 16 bytes of a UUID's text form (its hex digits, dashes skipped).
std::string uuidBytes(std::string_view text) {
  std::string bytes;
  int high = -1;
  for (const char c : text) {
    if (c == '-') continue;
    const int digit = c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10;
    if (high < 0) {
      high = digit;
    } else {
      bytes += static_cast<char>(high * 16 + digit);
      high = -1;
    }
  }
  return bytes;
}

// One table's rows on their way to the server: COPY lines, each the session's UUID and then the
// columns of a local query, sent whenever the buffer is full and at the end. With `binary` (one
// Wire per local column) the rows go in COPY's binary format, which the server parses faster.
class CopyStream {
 public:
  CopyStream(pg::Connection& connection, std::string copySql, std::string uuid,
             std::span<const Wire> binary = {})
      : connection_(connection),
        copySql_(std::move(copySql)),
        uuid_(std::move(uuid)),
        binary_(binary.begin(), binary.end()) {
    if (!binary_.empty()) {
      uuid_ = uuidBytes(uuid_);
      copySql_ += " WITH (FORMAT binary)";
    }
  }

  Status addRows(Statement& statement) {
    return detail::forEachRow(statement, [&](const Statement& row) -> Status {
      if (binary_.empty()) {
        addTextRow(row);
      } else {
        addBinaryRow(row);
      }
      ++rows_;
      if (data_.size() >= kCopyFlushBytes) return flush();
      return {};
    });
  }
  Status flush() {
    if (data_.empty()) return {};
    if (!binary_.empty()) appendBigEndian<std::int16_t>(data_, -1);  // the trailer
    auto status = connection_.copyIn(copySql_, data_);
    data_.clear();
    return status;
  }
  std::int64_t rows() const { return rows_; }

 private:
  void addTextRow(const Statement& row) {
    data_ += uuid_;
    for (int c = 0; c < row.columnCount(); ++c) {
      data_ += '\t';
      appendSqliteValue(data_, row, c);
    }
    data_ += '\n';
  }
  void addBinaryRow(const Statement& row) {
    if (data_.empty()) {
      static constexpr char kSignature[] = "PGCOPY\n\377\r\n";
      data_.append(kSignature, sizeof kSignature);  // with its terminating zero byte
      appendBigEndian<std::int32_t>(data_, 0);      // flags
      appendBigEndian<std::int32_t>(data_, 0);      // header extension length
    }
    appendBigEndian(data_, static_cast<std::int16_t>(binary_.size() + 1));
    appendBigEndian<std::int32_t>(data_, 16);
    data_ += uuid_;
    for (std::size_t c = 0; c < binary_.size(); ++c) {
      const int column = static_cast<int>(c);
      if (row.columnIsNull(column)) {
        appendBigEndian<std::int32_t>(data_, -1);
        continue;
      }
      switch (binary_[c]) {
        case Wire::Int4:
          appendBigEndian<std::int32_t>(data_, 4);
          appendBigEndian(data_, static_cast<std::int32_t>(row.columnInt(column)));
          break;
        case Wire::Int8:
          appendBigEndian<std::int32_t>(data_, 8);
          appendBigEndian(data_, row.columnInt(column));
          break;
        case Wire::Float8:
          appendBigEndian<std::int32_t>(data_, 8);
          appendBigEndian(data_, std::bit_cast<std::uint64_t>(row.columnDouble(column)));
          break;
      }
    }
  }

  pg::Connection& connection_;
  std::string copySql_;
  std::string uuid_;
  std::vector<Wire> binary_;
  std::string data_;
  std::int64_t rows_ = 0;
};

// The session columns a push never changes once archived, in this order, with their SQL types.
struct Column {
  const char* name;
  const char* type;
};
constexpr std::array<Column, 18> kSessionIdentity = {{{"bench_name", "text"},
                                                      {"host", "text"},
                                                      {"campaign_file_name", "text"},
                                                      {"campaign_text", "text"},
                                                      {"campaign_sha256", "text"},
                                                      {"bench_file_name", "text"},
                                                      {"bench_text", "text"},
                                                      {"bench_sha256", "text"},
                                                      {"software_version", "text"},
                                                      {"turntable_idn", "text"},
                                                      {"star_simulator_idn", "text"},
                                                      {"sensor_model", "text"},
                                                      {"sensor_serial", "text"},
                                                      {"sensor_frame_rate_hz", "float8"},
                                                      {"sensor_exposure_us", "bigint"},
                                                      {"operator_name", "text"},
                                                      {"notes", "text"},
                                                      {"started_utc", "text"}}};

std::vector<pg::Param> identityValues(const SessionRecord& r) {
  const SessionInfo& i = r.info;
  return {i.benchName,
          i.host,
          i.campaignFileName,
          i.campaignText,
          r.campaignSha256,
          i.benchFileName,
          i.benchText,
          r.benchSha256,
          i.softwareVersion,
          i.turntableIdn,
          i.starSimulatorIdn,
          i.sensor.model,
          i.sensor.serial,
          pg::realText(i.sensor.frameRateHz),
          std::to_string(i.sensor.exposureUs),
          i.operatorName,
          i.notes,
          i.startedUtc};
}

// A table of rows that only ever grow at the end (the file's row ids increase): the archive has
// the ones up to its largest source_id, the file's later ones are appended.
struct AppendTable {
  const char* table;               // in the archive and in the file
  std::string columns;             // the archive's, after session_uuid
  std::string localSelect;         // ?1 session, ?2 the archive's largest source_id; the columns' order
  const char* pointsOf = nullptr;  // analysis_runs: its points follow each new run
};

constexpr const char* kPositionOrdinals =
    "LEFT JOIN positions p ON p.id = t.position_id LEFT JOIN sequences q ON q.id = p.sequence_id ";

// Made once a push: the link counters' columns are their one list's (db/link_counter_columns.h).
std::array<AppendTable, 6> appendTables() {
  return {{
      {"events",
       "source_id, sequence_ordinal, position_ordinal, host_time_ns, severity, kind, device, message, action",
       "SELECT t.id, q.ordinal, p.ordinal, t.host_time_ns, t.severity, t.kind, t.device, t.message, t.action "
       "FROM events t "},
      {"health_frames",
       "source_id, sequence_ordinal, position_ordinal, host_time_ns, sensor_time_us, temperature_centi_c, "
       "sensor_status, frames_dropped_on_board",
       "SELECT t.id, q.ordinal, p.ordinal, t.host_time_ns, t.sensor_time_us, t.temperature_centi_c, "
       "t.sensor_status, t.frames_dropped_on_board FROM health_frames t "},
      {"link_counters",
       "source_id, sequence_ordinal, position_ordinal, host_time_ns, link_name, " + linkCounterColumnList(),
       "SELECT t.id, q.ordinal, p.ordinal, t.host_time_ns, t.link_name, " + linkCounterColumnList("t.") +
           " FROM link_counters t "},
      {"clock_estimates",
       "source_id, sequence_ordinal, position_ordinal, host_time_ns, offset_ns, drift_ppm, samples, "
       "residual_std_ns, valid",
       "SELECT t.id, q.ordinal, p.ordinal, t.host_time_ns, t.offset_ns, t.drift_ppm, t.samples, "
       "t.residual_std_ns, t.valid FROM clock_estimates t "},
      {"analysis_results", "source_id, sequence_ordinal, kind, result_json, created_utc",
       "SELECT t.id, q.ordinal, t.kind, t.result_json, t.created_utc FROM analysis_results t LEFT JOIN "
       "sequences "
       "q ON q.id = t.sequence_id "},
      {"analysis_runs",
       "source_id, created_utc, software_version, options_json, result_json, result_schema, model_source",
       "SELECT t.id, t.created_utc, t.software_version, t.options_json, t.result_json, t.result_schema, "
       "t.model_source FROM analysis_runs t ",
       "runs"},
  }};
}

constexpr const char* kSampleColumns =
    "session_uuid, sequence_ordinal, position_ordinal, sample_index, frame_counter, sensor_time_us, "
    "host_time_ns, exposure_us, sensor_status, star_count, x_px, y_px, grey_sum, peak, pixel_count, flags";
constexpr const char* kLocalSamples =
    "SELECT q.ordinal, p.ordinal, s.sample_index, s.frame_counter, s.sensor_time_us, s.host_time_ns, "
    "s.exposure_us, s.sensor_status, s.star_count, s.x_px, s.y_px, s.grey_sum, s.peak, s.pixel_count, "
    "s.flags "
    "FROM samples s JOIN positions p ON p.id = s.position_id JOIN sequences q ON q.id = p.sequence_id ";
// kLocalSamples' columns as the archive's types (db/src/archive_schema.cpp): the bulk of a push.
constexpr std::array<Wire, 15> kSampleWire = {Wire::Int8,   Wire::Int8, Wire::Int8, Wire::Int8, Wire::Int8,
                                              Wire::Int8,   Wire::Int8, Wire::Int4, Wire::Int8, Wire::Float8,
                                              Wire::Float8, Wire::Int8, Wire::Int4, Wire::Int4, Wire::Int4};
constexpr const char* kWindowColumns =
    "session_uuid, source_id, sequence_ordinal, position_ordinal, frame_counter, star_index, col0, row0, "
    "width_px, height_px, pixels_u16le";
constexpr const char* kLocalWindows =
    "SELECT w.id, q.ordinal, p.ordinal, w.frame_counter, w.star_index, w.col0, w.row0, w.width_px, "
    "w.height_px, w.pixels_u16le FROM raw_windows w JOIN positions p ON p.id = w.position_id JOIN sequences "
    "q "
    "ON q.id = p.sequence_id ";
constexpr const char* kPositionValues =
    "commanded_outer_deg, commanded_inner_deg, readback_outer_deg, readback_inner_deg, star_magnitude, "
    "star_band_lo_nm, star_band_hi_nm, star_status_bits, settle_time_ns, started_host_ns, finished_host_ns, "
    "status, attempts";

// "a, b" with `prefix` before each name: "p.a, p.b".
std::string qualified(std::string_view columns, std::string_view prefix) {
  std::string out;
  for (std::string_view rest = columns; !rest.empty();) {
    const std::size_t comma = rest.find(',');
    std::string_view name = rest.substr(0, comma);
    while (!name.empty() && name.front() == ' ') name.remove_prefix(1);
    out += fmt::format("{}{}{}", out.empty() ? "" : ", ", prefix, name);
    rest = comma == std::string_view::npos ? std::string_view{} : rest.substr(comma + 1);
  }
  return out;
}

class SessionPush {
 public:
  SessionPush(pg::Connection& server, sqlite::Connection& file, const SessionRecord& record, std::string from)
      : server_(server), file_(file), record_(record), from_(std::move(from)) {}

  Result<PushedSession> run() {
    result_.localId = record_.id;
    result_.uuid = record_.uuid;
    result_.status = record_.status;
    if (!isUuid(record_.uuid)) {
      return fail(Errc::Storage, fmt::format("{}: session {} has no UUID (\"{}\"): not pushed", file_.path(),
                                             record_.id, record_.uuid));
    }
    // One snapshot of the file for the whole session: what it holds is whole positions.
    auto snapshot = sqlite::Transaction::begin(file_, sqlite::Transaction::Kind::Deferred);
    if (!snapshot) return tl::unexpected(snapshot.error());
    auto transaction = pg::Transaction::begin(server_);
    if (!transaction) return tl::unexpected(transaction.error());
    if (auto s = query("SELECT pg_advisory_xact_lock(hashtextextended($1, 0))", {record_.uuid}); !s)
      return tl::unexpected(s.error());
    for (auto step : {&SessionPush::pushSessionRow, &SessionPush::pushSequences, &SessionPush::pushPositions,
                      &SessionPush::pushAppendTables}) {
      if (auto status = (this->*step)(); !status) return tl::unexpected(status.error());
    }
    if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
    return result_;
  }

 private:
  Result<pg::Rows> query(std::string_view sql, const std::vector<pg::Param>& params) {
    return server_.query(sql, params);
  }
  std::string where() const {
    return fmt::format("session {} of {} (UUID {})", record_.id, file_.path(), record_.uuid);
  }
  Status conflict(std::string_view what) const {
    return fail(Errc::Storage, fmt::format("{}: {}: refused, the archived rows are not overwritten (a "
                                           "session's identity is its UUID: this file's copy of it disagrees "
                                           "with the archive's)",
                                           where(), what));
  }

  Status pushSessionRow() {
    std::vector<pg::Param> values = identityValues(record_);
    std::string differs;
    for (std::size_t i = 0; i < kSessionIdentity.size(); ++i) {
      differs += fmt::format("{}({} IS DISTINCT FROM ${}::{})", i == 0 ? "" : ", ", kSessionIdentity[i].name,
                             i + 2, kSessionIdentity[i].type);
    }
    std::vector<pg::Param> params{record_.uuid};
    params.insert(params.end(), values.begin(), values.end());
    auto archived = query(fmt::format("SELECT {} FROM starbench.sessions WHERE uuid = $1", differs), params);
    if (!archived) return tl::unexpected(archived.error());
    const std::vector<pg::Param> state{std::string(toString(record_.status)), record_.statusReason,
                                       record_.endedUtc};
    if (archived->size() == 0) {
      std::string columns = "uuid, source_session_id";
      std::string placeholders = "$1, $2";
      std::vector<pg::Param> insert{record_.uuid, std::to_string(record_.id)};
      for (std::size_t i = 0; i < kSessionIdentity.size(); ++i) {
        columns += fmt::format(", {}", kSessionIdentity[i].name);
        placeholders += fmt::format(", ${}::{}", insert.size() + 1, kSessionIdentity[i].type);
        insert.push_back(values[i]);
      }
      columns += ", status, status_reason, ended_utc, pushed_from";
      placeholders += fmt::format(", ${}, ${}, ${}, ${}", insert.size() + 1, insert.size() + 2,
                                  insert.size() + 3, insert.size() + 4);
      insert.insert(insert.end(), state.begin(), state.end());
      insert.push_back(from_);
      auto inserted = query(
          fmt::format("INSERT INTO starbench.sessions ({}) VALUES ({})", columns, placeholders), insert);
      if (!inserted) return tl::unexpected(inserted.error());
      ++result_.rowsAdded;
      return {};
    }
    for (std::size_t i = 0; i < kSessionIdentity.size(); ++i) {
      if (archived->text(0, static_cast<int>(i)) == "t") {
        return conflict(fmt::format("its {} differs from the archived one", kSessionIdentity[i].name));
      }
    }
    // Status, its reason and the end time advance as the session goes on.
    auto advanced = query(
        "UPDATE starbench.sessions SET status = $2, status_reason = $3, ended_utc = $4, pushed_utc = now() "
        "WHERE uuid = $1 AND (status, status_reason, ended_utc) IS DISTINCT FROM ($2, $3, $4) RETURNING 1",
        {record_.uuid, state[0], state[1], state[2]});
    if (!advanced) return tl::unexpected(advanced.error());
    result_.statusAdvanced = advanced->size() > 0;
    return {};
  }

  // The file's rows of `localSelect` (?1: the session) into a temporary table shaped like
  // `columns` of the archive's `table`.
  Status stage(const char* table, const char* columns, const std::string& localSelect,
               const std::string& stageName) {
    if (auto s =
            server_.exec(fmt::format("CREATE TEMP TABLE {} ON COMMIT DROP AS SELECT session_uuid, {} FROM "
                                     "starbench.{} WITH NO DATA",
                                     stageName, columns, table)
                             .c_str());
        !s)
      return s;
    auto statement = file_.prepare(localSelect);
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, record_.id);
    CopyStream copy(server_, fmt::format("COPY {} FROM STDIN", stageName), record_.uuid);
    if (auto s = copy.addRows(*statement); !s) return s;
    return copy.flush();
  }

  Status pushSequences() {
    if (auto s =
            stage("sequences", "ordinal, procedure_name, scanned_axis, parameters_json, source_id",
                  "SELECT ordinal, procedure_name, scanned_axis, parameters_json, id FROM sequences WHERE "
                  "session_id = ?1 ORDER BY ordinal",
                  "stage_sequences");
        !s)
      return s;
    // A NULL source_id: archived before schema 2, filled below.
    auto differing = query(
        "SELECT s.ordinal FROM stage_sequences s JOIN starbench.sequences t USING (session_uuid, ordinal) "
        "WHERE (s.procedure_name, s.scanned_axis, s.parameters_json) IS DISTINCT FROM (t.procedure_name, "
        "t.scanned_axis, t.parameters_json) OR s.source_id <> t.source_id ORDER BY 1 LIMIT 1",
        {});
    if (!differing) return tl::unexpected(differing.error());
    if (differing->size() > 0) return conflict(fmt::format("sequence {} differs", differing->text(0, 0)));
    auto filled = query(
        "UPDATE starbench.sequences t SET source_id = s.source_id FROM stage_sequences s WHERE "
        "t.session_uuid = s.session_uuid AND t.ordinal = s.ordinal AND t.source_id IS NULL",
        {});
    if (!filled) return tl::unexpected(filled.error());
    auto added = query(
        "WITH added AS (INSERT INTO starbench.sequences (session_uuid, ordinal, procedure_name, "
        "scanned_axis, parameters_json, source_id) SELECT * FROM stage_sequences ON CONFLICT DO NOTHING "
        "RETURNING 1) SELECT count(*) FROM added",
        {});
    if (!added) return tl::unexpected(added.error());
    result_.rowsAdded += added->integer(0, 0);
    return {};
  }

  // Positions: new ones are added; a failed one that was measured again replaces the archived one
  // with its samples and windows; a complete one that differs is a conflict.
  Status pushPositions() {
    const std::string measured = fmt::format("sequence_ordinal, ordinal, {}", kPositionValues);
    const std::string columns = measured + ", source_id";
    const std::string local = fmt::format(
        "SELECT q.ordinal, p.ordinal, {}, p.id FROM positions p JOIN sequences q ON q.id = p.sequence_id "
        "WHERE q.session_id = ?1 ORDER BY q.ordinal, p.ordinal",
        qualified(kPositionValues, "p."));
    if (auto s = stage("positions", columns.c_str(), local, "stage_positions"); !s) return s;
    // The measurement; the file's row id (source_id) is compared where the archive has one (a
    // position archived before schema 2 has none until the fill below).
    const std::string distinct =
        fmt::format("ROW({}) IS DISTINCT FROM ROW({})", qualified(measured, "s."), qualified(measured, "t."));
    auto conflicting =
        query(fmt::format("SELECT s.sequence_ordinal, s.ordinal FROM stage_positions s JOIN "
                          "starbench.positions t USING (session_uuid, sequence_ordinal, ordinal) "
                          "WHERE t.status = 'complete' AND ({} OR s.source_id <> t.source_id) ORDER BY 1, 2 "
                          "LIMIT 1",
                          distinct),
              {});
    if (!conflicting) return tl::unexpected(conflicting.error());
    if (conflicting->size() > 0) {
      return conflict(fmt::format("position {} of sequence {} differs from its archived complete measurement",
                                  conflicting->text(0, 1), conflicting->text(0, 0)));
    }
    if (auto s =
            server_.exec(fmt::format("CREATE TEMP TABLE todo_positions ON COMMIT DROP AS SELECT "
                                     "s.sequence_ordinal, s.ordinal FROM stage_positions s LEFT JOIN "
                                     "starbench.positions t USING (session_uuid, sequence_ordinal, ordinal) "
                                     "WHERE t.ordinal IS NULL OR {} OR s.source_id <> t.source_id",
                                     distinct)
                             .c_str());
        !s)
      return s;
    auto filled = query(
        "UPDATE starbench.positions t SET source_id = s.source_id FROM stage_positions s WHERE "
        "t.session_uuid = s.session_uuid AND t.sequence_ordinal = s.sequence_ordinal AND t.ordinal = "
        "s.ordinal AND t.source_id IS NULL",
        {});
    if (!filled) return tl::unexpected(filled.error());
    for (const char* table : {"samples", "raw_windows"}) {
      auto deleted =
          query(fmt::format("DELETE FROM starbench.{} x USING todo_positions d WHERE x.session_uuid = "
                            "$1 AND x.sequence_ordinal = d.sequence_ordinal AND x.position_ordinal = "
                            "d.ordinal",
                            table),
                {record_.uuid});
      if (!deleted) return tl::unexpected(deleted.error());
    }
    auto replaced = query(
        "DELETE FROM starbench.positions x USING todo_positions d WHERE x.session_uuid = $1 AND "
        "x.sequence_ordinal = d.sequence_ordinal AND x.ordinal = d.ordinal",
        {record_.uuid});
    if (!replaced) return tl::unexpected(replaced.error());
    auto todo =
        query(fmt::format("WITH added AS (INSERT INTO starbench.positions (session_uuid, {0}) SELECT "
                          "s.* FROM stage_positions s JOIN todo_positions d USING (sequence_ordinal, "
                          "ordinal) RETURNING sequence_ordinal, ordinal) SELECT * FROM added ORDER BY 1, "
                          "2",
                          columns),
              {});
    if (!todo) return tl::unexpected(todo.error());
    result_.positionsAdded = todo->size();
    result_.rowsAdded += todo->size();
    auto all = file_.prepare(
        "SELECT count(*) FROM positions p JOIN sequences q ON q.id = p.sequence_id WHERE q.session_id = ?1");
    if (!all) return tl::unexpected(all.error());
    all->bind(1, record_.id);
    if (auto row = all->step(); !row) return tl::unexpected(row.error());
    // Every position of the snapshot is archived once this transaction commits.
    result_.positionsArchived = all->columnInt(0);
    if (todo->size() == 0) return {};
    const bool whole = all->columnInt(0) == todo->size();
    for (auto [copyColumns, localSelect, counter] :
         {std::tuple{kSampleColumns, kLocalSamples, &result_.samplesAdded},
          std::tuple{kWindowColumns, kLocalWindows, static_cast<std::int64_t*>(nullptr)}}) {
      CopyStream copy(server_,
                      fmt::format("COPY starbench.{} ({}) FROM STDIN",
                                  counter != nullptr ? "samples" : "raw_windows", copyColumns),
                      record_.uuid,
                      counter != nullptr ? std::span<const Wire>(kSampleWire) : std::span<const Wire>{});
      // Every position (a first push): one walk over the session; else one position at a time.
      const std::string order = counter != nullptr ? "s.sample_index" : "w.id";
      auto statement = file_.prepare(
          whole ? fmt::format("{} WHERE q.session_id = ?1 ORDER BY q.ordinal, p.ordinal, {}", localSelect,
                              order)
                : fmt::format("{} WHERE q.session_id = ?1 AND q.ordinal = ?2 AND p.ordinal = ?3 ORDER BY {}",
                              localSelect, order));
      if (!statement) return tl::unexpected(statement.error());
      for (int i = 0; i < (whole ? 1 : todo->size()); ++i) {
        statement->reset();
        statement->bind(1, record_.id);
        if (!whole) statement->bind(2, todo->integer(i, 0)).bind(3, todo->integer(i, 1));
        if (auto s = copy.addRows(*statement); !s) return s;
      }
      if (auto s = copy.flush(); !s) return s;
      if (counter != nullptr) *counter = copy.rows();
      result_.rowsAdded += copy.rows();
    }
    return {};
  }

  Status pushAppendTables() {
    std::int64_t runsBefore = 0;
    for (const AppendTable& table : appendTables()) {
      auto archived =
          query(fmt::format("SELECT count(*), coalesce(max(source_id), 0) FROM starbench.{} WHERE "
                            "session_uuid = $1",
                            table.table),
                {record_.uuid});
      if (!archived) return tl::unexpected(archived.error());
      const std::int64_t count = archived->integer(0, 0);
      const std::int64_t last = archived->integer(0, 1);
      auto local = file_.prepare(
          fmt::format("SELECT count(*) FROM {} WHERE session_id = ?1 AND id <= ?2", table.table));
      if (!local) return tl::unexpected(local.error());
      local->bind(1, record_.id).bind(2, last);
      if (auto row = local->step(); !row) return tl::unexpected(row.error());
      if (local->columnInt(0) != count) {
        return conflict(fmt::format("the archive holds {} rows of {} up to row {}, this file {}", count,
                                    table.table, last, local->columnInt(0)));
      }
      const bool hasPositions =
          std::string_view(table.localSelect).find("q.ordinal, p.ordinal") != std::string_view::npos;
      auto rows = file_.prepare(fmt::format("{}{}WHERE t.session_id = ?1 AND t.id > ?2 ORDER BY t.id",
                                            table.localSelect, hasPositions ? kPositionOrdinals : ""));
      if (!rows) return tl::unexpected(rows.error());
      rows->bind(1, record_.id).bind(2, last);
      CopyStream copy(
          server_, fmt::format("COPY starbench.{} (session_uuid, {}) FROM STDIN", table.table, table.columns),
          record_.uuid);
      if (auto s = copy.addRows(*rows); !s) return s;
      if (auto s = copy.flush(); !s) return s;
      result_.rowsAdded += copy.rows();
      if (table.pointsOf != nullptr) runsBefore = last;
    }
    return pushRunPoints(runsBefore);
  }

  // The points of the runs after `runsBefore` (the ones just appended).
  Status pushRunPoints(std::int64_t runsBefore) {
    struct Points {
      const char* table;
      const char* values;
    };
    const Points points[] = {
        {"analysis_scurve_points",
         "commanded_deg, true_px, true_subpixel, measured_px, error_px, fitted_px, compensated_error_px, "
         "compensated_given_model_error_px"},
        {"analysis_grid_points",
         "outer_deg, inner_deg, residual_x_px, residual_y_px, accuracy_x_arcsec, accuracy_y_arcsec, "
         "residual_after_x_px, residual_after_y_px, accuracy_after_x_arcsec, accuracy_after_y_arcsec"},
    };
    for (const Points& p : points) {
      const std::string localValues = ", " + qualified(p.values, "a.");
      auto rows = file_.prepare(fmt::format(
          "SELECT a.run_id, q.ordinal, a.position_ordinal{} FROM {} a JOIN analysis_runs r ON r.id = "
          "a.run_id "
          "JOIN sequences q ON q.id = a.sequence_id WHERE r.session_id = ?1 AND r.id > ?2 ORDER BY a.run_id, "
          "q.ordinal, a.position_ordinal",
          localValues, p.table));
      if (!rows) return tl::unexpected(rows.error());
      rows->bind(1, record_.id).bind(2, runsBefore);
      CopyStream copy(server_,
                      fmt::format("COPY starbench.{} (session_uuid, run_source_id, sequence_ordinal, "
                                  "position_ordinal, {}) FROM STDIN",
                                  p.table, p.values),
                      record_.uuid);
      if (auto s = copy.addRows(*rows); !s) return s;
      if (auto s = copy.flush(); !s) return s;
      result_.rowsAdded += copy.rows();
    }
    return {};
  }

  pg::Connection& server_;
  sqlite::Connection& file_;
  const SessionRecord& record_;
  std::string from_;
  PushedSession result_;
};

std::string thisHost() {
  std::array<char, 256> name{};
  if (::gethostname(name.data(), name.size() - 1) != 0) return "unknown";
  return name.data();
}

// The file's store (for its session rows) and a read connection of its own (for the snapshot).
Result<std::pair<Store, sqlite::Connection>> openFile(const std::filesystem::path& path) {
  // The sessions need their UUIDs: a file older than schema 4 is upgraded as a writer would.
  auto store = Store::openReadOnly(path);
  if (store && store->schemaVersion() < kSchemaVersion) store = Store::open(path, OpenMode::OpenExisting);
  if (!store) return tl::unexpected(store.error());
  auto file =
      ::sb::db::schema::openConnection(path, OpenMode::OpenExisting, ::sb::db::schema::Access::ReadOnly);
  if (!file) return tl::unexpected(file.error());
  return std::pair{std::move(*store), std::move(*file)};
}

Result<pg::Connection> connectToArchive(const std::string& url, int connectTimeoutS) {
  auto server = pg::Connection::connect(url, connectTimeoutS);
  if (!server) return tl::unexpected(server.error());
  auto version = schema::version(*server);
  if (!version) return tl::unexpected(version.error());
  if (*version < kArchiveSchemaVersion) {
    return fail(
        Errc::Storage,
        fmt::format("{}: the archive's schema is at version {}, this program needs {}: run `starbench "
                    "archive init --to URL` once",
                    server->name(), *version, kArchiveSchemaVersion));
  }
  return server;
}

}  // namespace

struct Pusher::Impl {
  Impl(Store s, sqlite::Connection f, std::string u, std::string fr, int timeout)
      : store(std::move(s)),
        file(std::move(f)),
        url(std::move(u)),
        name(redactUrl(url)),
        from(std::move(fr)),
        connectTimeoutS(timeout) {}
  Store store;
  sqlite::Connection file;
  std::optional<sqlite::Connection> writable;  // opened by the first event
  std::string url;
  std::string name;
  std::string from;
  int connectTimeoutS = 0;
  std::optional<pg::Connection> server;
  std::mutex socketMutex;  // guards `socket` against abort() from another thread
  int socket = -1;

  void setServer(std::optional<pg::Connection> connection) {
    std::lock_guard lock(socketMutex);
    server = std::move(connection);
    socket = server ? PQsocket(server->get()) : -1;
  }
};

Pusher::Pusher(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Pusher::~Pusher() = default;

Result<std::unique_ptr<Pusher>> Pusher::open(const std::filesystem::path& store, const std::string& url,
                                             int connectTimeoutS) {
  auto opened = openFile(store);
  if (!opened) return tl::unexpected(opened.error());
  const std::string from = fmt::format("{}:{}", thisHost(), std::filesystem::absolute(store).string());
  return std::unique_ptr<Pusher>(new Pusher(std::make_unique<Impl>(
      std::move(opened->first), std::move(opened->second), url, from, connectTimeoutS)));
}

const std::string& Pusher::serverName() const {
  return impl_->name;
}

Result<PushedSession> Pusher::push(SessionId session) {
  Impl& m = *impl_;
  if (!m.server) {
    auto server = connectToArchive(m.url, m.connectTimeoutS);
    if (!server) return tl::unexpected(server.error());
    m.setServer(std::move(*server));
  }
  auto record = m.store.session(session);
  if (!record) return tl::unexpected(record.error());
  auto pushed = SessionPush(*m.server, m.file, *record, m.from).run();
  if (!pushed && PQstatus(m.server->get()) != CONNECTION_OK) m.setServer(std::nullopt);
  return pushed;
}

Result<std::int64_t> Pusher::storedPositions(SessionId session) {
  auto count = impl_->file.prepare(
      "SELECT count(*) FROM positions p JOIN sequences q ON q.id = p.sequence_id WHERE q.session_id = ?1");
  if (!count) return tl::unexpected(count.error());
  count->bind(1, session);
  if (auto row = count->step(); !row) return tl::unexpected(row.error());
  return count->columnInt(0);
}

Status Pusher::recordEvent(SessionId session, const EventRecord& event) {
  Impl& m = *impl_;
  if (!m.writable) {
    auto writable = ::sb::db::schema::openConnection(m.store.path(), OpenMode::OpenExisting,
                                                     ::sb::db::schema::Access::ReadWrite);
    if (!writable) return tl::unexpected(writable.error());
    m.writable = std::move(*writable);
  }
  auto insert = m.writable->prepare(
      "INSERT INTO events (session_id, position_id, host_time_ns, severity, kind, device, message, action) "
      "SELECT ?1, NULL, max(coalesce((SELECT max(host_time_ns) FROM events WHERE session_id = ?1), 0), "
      "coalesce((SELECT max(p.finished_host_ns) FROM positions p JOIN sequences q ON q.id = p.sequence_id "
      "WHERE q.session_id = ?1), 0)), ?2, ?3, ?4, ?5, ?6");
  if (!insert) return tl::unexpected(insert.error());
  insert->bind(1, session)
      .bind(2, toString(event.severity))
      .bind(3, event.kind)
      .bind(4, event.device)
      .bind(5, event.message)
      .bind(6, toString(event.action));
  return insert->run();
}

void Pusher::abort() {
  std::lock_guard lock(impl_->socketMutex);
  if (impl_->socket >= 0) ::shutdown(impl_->socket, SHUT_RDWR);
}

Result<std::vector<PushedSession>> push(const std::filesystem::path& path,
                                        const std::vector<SessionId>& sessions, const std::string& url) {
  auto file = openFile(path);
  if (!file) return tl::unexpected(file.error());
  auto& [store, connection] = *file;
  auto server = connectToArchive(url, 0);
  if (!server) return tl::unexpected(server.error());
  std::vector<SessionId> ids = sessions;
  if (ids.empty()) {
    auto all = store.sessions();
    if (!all) return tl::unexpected(all.error());
    for (const auto& s : *all) ids.push_back(s.id);
  }
  const std::string from = fmt::format("{}:{}", thisHost(), std::filesystem::absolute(path).string());
  std::vector<PushedSession> pushed;
  for (const SessionId id : ids) {
    auto record = store.session(id);
    if (!record) return tl::unexpected(record.error());
    auto one = SessionPush(*server, connection, *record, from).run();
    if (!one) return tl::unexpected(one.error());
    pushed.push_back(*one);
  }
  return pushed;
}

}  // namespace sb::db::archive
