#include "db/store.h"

#include <fmt/format.h>

#include <array>
#include <chrono>
#include <cmath>
#include <ctime>
#include <functional>
#include <map>
#include <random>

#include "db/link_counter_columns.h"
#include "db/sha256.h"
#include "lease.h"
#include "schema.h"
#include "sqlite.h"
#include "store_internal.h"

namespace sb::db {

struct Store::Impl {
  sqlite::Connection connection;
  bool readOnly = false;
  int schemaVersion = kSchemaVersion;
};

namespace {

using detail::exists;
using detail::forEachRow;
using detail::refuseReadOnly;
using sqlite::Statement;

// Runs `sql`, whose one parameter ?1 is `id` (a session, sequence or position), calling onRow for
// each row it yields.
template <class OnRow>
Status forEachRowOf(sqlite::Connection& connection, std::string_view sql, std::int64_t id, OnRow&& onRow) {
  auto statement = connection.prepare(sql);
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, id);
  return forEachRow(*statement, std::forward<OnRow>(onRow));
}

// The count `sql` (one parameter ?1 = `id`) yields; 0 when it yields no row.
Result<std::int64_t> countOf(sqlite::Connection& connection, std::string_view sql, std::int64_t id) {
  auto statement = connection.prepare(sql);
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, id);
  auto row = statement->step();
  if (!row) return tl::unexpected(row.error());
  return *row ? statement->columnInt(0) : 0;
}

constexpr const char* kSessionColumns =
    "s.id, s.campaign_file_name, s.campaign_text, s.campaign_sha256, s.bench_file_name, s.bench_text, "
    "s.bench_sha256, s.software_version, s.turntable_idn, s.star_simulator_idn, s.sensor_model, "
    "s.sensor_serial, "
    "s.sensor_frame_rate_hz, s.sensor_exposure_us, s.operator_name, s.notes, s.started_utc, s.ended_utc, "
    "s.status, "
    "s.status_reason";

// The sessions with their lease columns (20..23) and identity (24..26); a version-1 file has no
// lease table, a file older than version 4 no identity.
std::string sessionQuery(int schemaVersion, std::string_view where) {
  const char* identity = schemaVersion >= 4 ? "s.uuid, s.bench_name, s.host" : "'', '', ''";
  if (schemaVersion < 2) {
    return fmt::format("SELECT {}, NULL, NULL, NULL, NULL, {} FROM sessions s {} ORDER BY s.id",
                       kSessionColumns, identity, where);
  }
  return fmt::format(
      "SELECT {}, l.pid, l.host, l.started_utc, l.process_start, {} FROM sessions s LEFT JOIN "
      "session_leases l ON l.session_id = s.id {} ORDER BY s.id",
      kSessionColumns, identity, where);
}

Result<SessionRecord> readSession(const Statement& row) {
  SessionRecord record;
  record.id = row.columnInt(0);
  record.info.campaignFileName = row.columnText(1);
  record.info.campaignText = row.columnText(2);
  record.campaignSha256 = row.columnText(3);
  record.info.benchFileName = row.columnText(4);
  record.info.benchText = row.columnText(5);
  record.benchSha256 = row.columnText(6);
  record.info.softwareVersion = row.columnText(7);
  record.info.turntableIdn = row.columnText(8);
  record.info.starSimulatorIdn = row.columnText(9);
  record.info.sensor.model = row.columnText(10);
  record.info.sensor.serial = row.columnText(11);
  record.info.sensor.frameRateHz = row.columnDouble(12);
  record.info.sensor.exposureUs = row.columnInt(13);
  record.info.operatorName = row.columnText(14);
  record.info.notes = row.columnText(15);
  record.info.startedUtc = row.columnText(16);
  if (!row.columnIsNull(17)) record.endedUtc = row.columnText(17);
  auto status = parseSessionStatus(row.columnText(18));
  if (!status) return tl::unexpected(status.error());
  record.status = *status;
  record.statusReason = row.columnText(19);
  record.uuid = row.columnText(24);
  record.info.benchName = row.columnText(25);
  record.info.host = row.columnText(26);
  if (!row.columnIsNull(20)) {
    record.lease =
        SessionLease{row.columnInt(20), row.columnText(21), row.columnText(22), row.columnText(23)};
  }
  // Only a writer may change the row; a reader says what the row cannot know.
  if (record.status == SessionStatus::Running) {
    if (!record.lease) {
      record.writerGone = true;
      record.status = SessionStatus::Interrupted;
      record.statusReason = "stored as running, but no process holds it (its writer was killed)";
    } else if (lease::holderGone(*record.lease)) {
      record.writerGone = true;
      record.status = SessionStatus::Interrupted;
      record.statusReason =
          fmt::format("stored as running, but its writer ({}) is gone", lease::describe(*record.lease));
    }
  }
  return record;
}

constexpr const char* kPositionColumns =
    "id, sequence_id, ordinal, commanded_outer_deg, commanded_inner_deg, readback_outer_deg, "
    "readback_inner_deg, "
    "star_magnitude, star_band_lo_nm, star_band_hi_nm, star_status_bits, settle_time_ns, started_host_ns, "
    "finished_host_ns, status, attempts";

Result<StoredPosition> readPosition(const Statement& row) {
  StoredPosition stored;
  stored.id = row.columnInt(0);
  PositionRecord& p = stored.record;
  p.sequenceId = row.columnInt(1);
  p.ordinal = row.columnInt(2);
  p.commandedOuterDeg = row.columnDouble(3);
  p.commandedInnerDeg = row.columnDouble(4);
  p.readbackOuterDeg = row.columnOptionalDouble(5);
  p.readbackInnerDeg = row.columnOptionalDouble(6);
  p.starMagnitude = row.columnOptionalDouble(7);
  p.starBandLoNm = row.columnOptionalInt(8);
  p.starBandHiNm = row.columnOptionalInt(9);
  p.starStatusBits = row.columnOptionalInt(10);
  p.settleTimeNs = row.columnInt(11);
  p.startedHostNs = row.columnInt(12);
  p.finishedHostNs = row.columnInt(13);
  auto status = parsePositionStatus(row.columnText(14));
  if (!status) return tl::unexpected(status.error());
  p.status = *status;
  p.attempts = row.columnInt(15);
  return stored;
}

// host_time_ns, link_name and the counters: the columns readLinkCounters reads.
std::string linkCounterSelectList() {
  return "host_time_ns, link_name, " + linkCounterColumnList();
}

// The columns of linkCounterSelectList(), from column `first` on.
LinkCountersRecord readLinkCounters(const Statement& row, int first) {
  LinkCountersRecord c;
  c.hostTimeNs = row.columnInt(first);
  c.linkName = row.columnText(first + 1);
  int column = first + 2;
  for (const LinkCounterColumn& counter : kLinkCounterColumns) {
    c.*counter.member = static_cast<std::uint64_t>(row.columnInt(column++));
  }
  return c;
}

constexpr const char* kSampleColumns =
    "sample_index, frame_counter, sensor_time_us, host_time_ns, exposure_us, sensor_status, star_count, "
    "x_px, "
    "y_px, grey_sum, peak, pixel_count, flags";

SampleRecord readSample(const Statement& row, int first) {
  SampleRecord s;
  s.index = row.columnInt(first + 0);
  s.frameCounter = static_cast<std::uint32_t>(row.columnInt(first + 1));
  s.sensorTimeUs = static_cast<std::uint64_t>(row.columnInt(first + 2));
  s.hostTimeNs = row.columnInt(first + 3);
  s.exposureUs = static_cast<std::uint32_t>(row.columnInt(first + 4));
  s.sensorStatus = static_cast<std::uint16_t>(row.columnInt(first + 5));
  s.starCount = static_cast<std::uint32_t>(row.columnInt(first + 6));
  s.xPx = row.columnDouble(first + 7);
  s.yPx = row.columnDouble(first + 8);
  s.greySum = static_cast<std::uint32_t>(row.columnInt(first + 9));
  s.peak = static_cast<std::uint16_t>(row.columnInt(first + 10));
  s.pixelCount = static_cast<std::uint8_t>(row.columnInt(first + 11));
  s.flags = static_cast<std::uint8_t>(row.columnInt(first + 12));
  return s;
}

Status insertLease(sqlite::Connection& connection, SessionId id);

}  // namespace

std::string utcNowIso8601() {
  const auto now = std::chrono::system_clock::now();
  const std::time_t seconds = std::chrono::system_clock::to_time_t(now);
  const auto millis =
      std::chrono::duration_cast<std::chrono::milliseconds>(now.time_since_epoch()).count() % 1000;
  std::tm utc{};
  gmtime_r(&seconds, &utc);
  return fmt::format("{:04}-{:02}-{:02}T{:02}:{:02}:{:02}.{:03}Z", utc.tm_year + 1900, utc.tm_mon + 1,
                     utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec, millis);
}

namespace {

Status insertLease(sqlite::Connection& connection, SessionId id) {
  const SessionLease me = lease::thisProcess(utcNowIso8601());
  auto statement = connection.prepare(
      "INSERT INTO session_leases (session_id, pid, host, process_start, started_utc) VALUES (?1, ?2, ?3, "
      "?4, ?5)");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, id).bind(2, me.pid).bind(3, me.host).bind(4, me.processStart).bind(5, me.startedUtc);
  return statement->run();
}

}  // namespace

std::string newUuid() {
  // random_device is the OS's entropy source on Linux (getrandom / /dev/urandom).
  std::random_device source;
  std::array<std::uint8_t, 16> bytes{};
  for (std::size_t i = 0; i < bytes.size(); i += 4) {
    const std::uint32_t word = source();
    for (std::size_t k = 0; k < 4; ++k) bytes[i + k] = static_cast<std::uint8_t>(word >> (8 * k));
  }
  bytes[6] = static_cast<std::uint8_t>((bytes[6] & 0x0f) | 0x40);  // version 4
  bytes[8] = static_cast<std::uint8_t>((bytes[8] & 0x3f) | 0x80);  // RFC 4122 variant
  std::string text;
  text.reserve(36);
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (i == 4 || i == 6 || i == 8 || i == 10) text += '-';
    text += fmt::format("{:02x}", bytes[i]);
  }
  return text;
}

bool isUuid(std::string_view text) {
  if (text.size() != 36) return false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (i == 8 || i == 13 || i == 18 || i == 23) {
      if (c != '-') return false;
    } else if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) {
      return false;
    }
  }
  return true;
}

Store::Store(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Store::Store(Store&&) noexcept = default;
Store& Store::operator=(Store&&) noexcept = default;
Store::~Store() = default;

Result<Store> Store::open(const std::filesystem::path& path, OpenMode mode) {
  auto connection = schema::openConnection(path, mode, schema::Access::ReadWrite);
  if (!connection) return tl::unexpected(connection.error());
  return Store(std::make_unique<Impl>(Impl{std::move(*connection), false, kSchemaVersion}));
}

Result<Store> Store::openReadOnly(const std::filesystem::path& path) {
  auto connection = schema::openConnection(path, OpenMode::OpenExisting, schema::Access::ReadOnly);
  if (!connection) return tl::unexpected(connection.error());
  auto version = schema::schemaVersion(*connection);
  if (!version) return tl::unexpected(version.error());
  return Store(std::make_unique<Impl>(Impl{std::move(*connection), true, *version}));
}

int Store::schemaVersion() const {
  return impl_->schemaVersion;
}

const std::string& Store::path() const {
  return impl_->connection.path();
}
bool Store::readOnly() const {
  return impl_->readOnly;
}
sqlite::Connection& Store::connection() const {
  return impl_->connection;
}

Result<SessionId> Store::createSession(const SessionInfo& info) {
  if (auto status = refuseReadOnly(*this, "create a session"); !status) return tl::unexpected(status.error());
  if (!std::isfinite(info.sensor.frameRateHz) || info.sensor.frameRateHz < 0.0) {
    return fail(Errc::InvalidArgument,
                fmt::format("{}: session: sensor frame rate {} Hz is not a finite value >= 0", path(),
                            info.sensor.frameRateHz));
  }
  if (info.sensor.exposureUs < 0) {
    return fail(Errc::InvalidArgument, fmt::format("{}: session: sensor exposure {} us is negative", path(),
                                                   info.sensor.exposureUs));
  }
  auto statement = connection().prepare(
      "INSERT INTO sessions (campaign_file_name, campaign_text, campaign_sha256, bench_file_name, "
      "bench_text, "
      "bench_sha256, software_version, turntable_idn, star_simulator_idn, sensor_model, sensor_serial, "
      "sensor_frame_rate_hz, sensor_exposure_us, operator_name, notes, started_utc, ended_utc, status, "
      "status_reason, uuid, bench_name, host) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, "
      "?13, "
      "?14, ?15, ?16, NULL, 'running', '', ?17, ?18, ?19)");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, info.campaignFileName)
      .bind(2, info.campaignText)
      .bind(3, sha256Hex(info.campaignText))
      .bind(4, info.benchFileName)
      .bind(5, info.benchText)
      .bind(6, sha256Hex(info.benchText))
      .bind(7, info.softwareVersion)
      .bind(8, info.turntableIdn)
      .bind(9, info.starSimulatorIdn)
      .bind(10, info.sensor.model)
      .bind(11, info.sensor.serial)
      .bind(12, info.sensor.frameRateHz)
      .bind(13, info.sensor.exposureUs)
      .bind(14, info.operatorName)
      .bind(15, info.notes)
      .bind(16, info.startedUtc.empty() ? utcNowIso8601() : info.startedUtc)
      .bind(17, newUuid())
      .bind(18, info.benchName)
      .bind(19, info.host.empty() ? lease::thisProcess("").host : info.host);
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Immediate);
  if (!transaction) return tl::unexpected(transaction.error());
  if (auto status = statement->run(); !status) return tl::unexpected(status.error());
  const SessionId id = connection().lastInsertRowId();
  if (auto status = insertLease(connection(), id); !status) return tl::unexpected(status.error());
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return id;
}

Status Store::checkSession(SessionId id) const {
  auto statement = connection().prepare("SELECT min(id), max(id), count(*), sum(id = ?1) FROM sessions");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, id);
  auto row = statement->step();
  if (!row) return tl::unexpected(row.error());
  if (*row && statement->columnInt(3) > 0) return {};
  if (!*row || statement->columnInt(2) == 0) {
    return fail(Errc::NotFound, fmt::format("no session {}: {} has no sessions", id, path()));
  }
  const std::int64_t first = statement->columnInt(0);
  const std::int64_t last = statement->columnInt(1);
  const std::int64_t count = statement->columnInt(2);
  const std::string range = first == last ? fmt::format("the only session is {}", first)
                            : count == last - first + 1
                                ? fmt::format("sessions are {}..{}", first, last)
                                : fmt::format("sessions are {} between {} and {}", count, first, last);
  return fail(Errc::NotFound, fmt::format("no session {} in {}; {}", id, path(), range));
}

Result<LeaseClaim> Store::claimSession(SessionId id) {
  if (auto status = refuseReadOnly(*this, "write a session"); !status) return tl::unexpected(status.error());
  // IMMEDIATE: of two processes claiming at once, the second reads the first's lease.
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Immediate);
  if (!transaction) return tl::unexpected(transaction.error());
  auto record = session(id);
  if (!record) return tl::unexpected(record.error());
  LeaseClaim claim;
  if (record->lease && lease::isThisProcess(*record->lease)) return claim;
  const bool held = record->lease.has_value();
  if (held && !lease::holderGone(*record->lease)) {
    return fail(Errc::Storage, fmt::format("{}: session {} is being written by {}; not touched", path(), id,
                                           lease::describe(*record->lease)));
  }
  // Held by a dead process, or a running session nobody holds: its writer was killed.
  const bool writerDied = held || record->writerGone;
  if (writerDied) {
    claim.tookOver = true;
    claim.message = held ? fmt::format("took over session {} from its dead writer ({})", id,
                                       lease::describe(*record->lease))
                         : fmt::format("took over session {}, left running by a writer that is gone", id);
    auto last =
        connection().prepare("SELECT coalesce(max(host_time_ns), 0) FROM events WHERE session_id = ?1");
    if (!last) return tl::unexpected(last.error());
    last->bind(1, id);
    auto row = last->step();
    if (!row) return tl::unexpected(row.error());
    // Sorted after the dead run's own events: that is when it happened on that run's time line.
    const std::int64_t at = *row ? last->columnInt(0) : 0;
    last->reset();
    auto event = connection().prepare(
        "INSERT INTO events (session_id, position_id, host_time_ns, severity, kind, device, message, action) "
        "VALUES (?1, NULL, ?2, 'warning', 'lease_takeover', 'runner', ?3, 'none')");
    if (!event) return tl::unexpected(event.error());
    event->bind(1, id).bind(2, at).bind(3, claim.message);
    if (auto status = event->run(); !status) return tl::unexpected(status.error());
  }
  if (record->writerGone) {
    // Stored as running (the reader inferred interrupted): store what it really is.
    if (auto status = setSessionStatus(id, SessionStatus::Interrupted, record->statusReason); !status)
      return tl::unexpected(status.error());
  }
  auto drop = connection().prepare("DELETE FROM session_leases WHERE session_id = ?1");
  if (!drop) return tl::unexpected(drop.error());
  drop->bind(1, id);
  if (auto status = drop->run(); !status) return tl::unexpected(status.error());
  if (auto status = insertLease(connection(), id); !status) return tl::unexpected(status.error());
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return claim;
}

Status Store::releaseSession(SessionId id) {
  if (auto status = refuseReadOnly(*this, "release a session"); !status) return status;
  const SessionLease me = lease::thisProcess("");
  auto statement =
      connection().prepare("DELETE FROM session_leases WHERE session_id = ?1 AND pid = ?2 AND host = ?3");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, id).bind(2, me.pid).bind(3, me.host);
  return statement->run();
}

Status Store::setSessionStatus(SessionId id, SessionStatus status, std::string_view reason) {
  if (auto refused = refuseReadOnly(*this, "change a session's status"); !refused) return refused;
  const bool ended = status == SessionStatus::Completed || status == SessionStatus::Aborted ||
                     status == SessionStatus::Failed || status == SessionStatus::Interrupted;
  auto statement = connection().prepare(
      "UPDATE sessions SET status = ?1, status_reason = ?2, ended_utc = ?3 "
      "WHERE id = ?4");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, toString(status)).bind(2, reason).bind(4, id);
  if (ended) {
    statement->bind(3, utcNowIso8601());
  } else {
    statement->bindNull(3);
  }
  if (auto result = statement->run(); !result) return result;
  if (sqlite3_changes(connection().get()) == 0) {
    return fail(Errc::NotFound, fmt::format("{}: no session {}", path(), id));
  }
  return {};
}

Result<SequenceId> Store::addSequence(const SequenceInfo& info) {
  if (auto status = refuseReadOnly(*this, "add a sequence"); !status) return tl::unexpected(status.error());
  const std::string where = fmt::format("{}: session {} sequence {}", path(), info.sessionId, info.ordinal);
  if (info.scannedAxis != "outer" && info.scannedAxis != "inner" && info.scannedAxis != "both" &&
      info.scannedAxis != "none") {
    return fail(
        Errc::InvalidArgument,
        fmt::format("{}: scanned axis \"{}\" is not outer, inner, both or none", where, info.scannedAxis));
  }
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Immediate);
  if (!transaction) return tl::unexpected(transaction.error());
  auto session = exists(connection(), "SELECT 1 FROM sessions WHERE id = ?1", info.sessionId);
  if (!session) return tl::unexpected(session.error());
  if (!*session) return fail(Errc::NotFound, fmt::format("{}: no such session", where));
  {
    auto duplicate = connection().prepare("SELECT 1 FROM sequences WHERE session_id = ?1 AND ordinal = ?2");
    if (!duplicate) return tl::unexpected(duplicate.error());
    duplicate->bind(1, info.sessionId).bind(2, info.ordinal);
    auto found = duplicate->step();
    if (!found) return tl::unexpected(found.error());
    if (*found) return fail(Errc::InvalidArgument, fmt::format("{}: already stored", where));
  }
  auto valid = detail::isValidJson(connection(), info.parametersJson);
  if (!valid) return tl::unexpected(valid.error());
  if (!*valid) return fail(Errc::InvalidArgument, fmt::format("{}: parameters are not valid JSON", where));
  auto statement = connection().prepare(
      "INSERT INTO sequences (session_id, ordinal, procedure_name, scanned_axis, parameters_json) "
      "VALUES (?1, ?2, ?3, ?4, ?5)");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, info.sessionId)
      .bind(2, info.ordinal)
      .bind(3, info.procedureName)
      .bind(4, info.scannedAxis)
      .bind(5, info.parametersJson);
  if (auto status = statement->run(); !status) return tl::unexpected(status.error());
  const SequenceId id = connection().lastInsertRowId();
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return id;
}

Result<std::int64_t> Store::addAnalysisResult(SessionId session, std::optional<SequenceId> sequence,
                                              std::string_view kind, std::string_view resultJson) {
  if (auto status = refuseReadOnly(*this, "add an analysis result"); !status)
    return tl::unexpected(status.error());
  const std::string where = fmt::format("{}: session {} analysis result \"{}\"", path(), session, kind);
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Immediate);
  if (!transaction) return tl::unexpected(transaction.error());
  auto found = exists(connection(), "SELECT 1 FROM sessions WHERE id = ?1", session);
  if (!found) return tl::unexpected(found.error());
  if (!*found) return fail(Errc::NotFound, fmt::format("{}: no such session", where));
  if (sequence) {
    auto statement = connection().prepare("SELECT 1 FROM sequences WHERE id = ?1 AND session_id = ?2");
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, *sequence).bind(2, session);
    auto row = statement->step();
    if (!row) return tl::unexpected(row.error());
    if (!*row)
      return fail(Errc::NotFound, fmt::format("{}: sequence id {} is not in this session", where, *sequence));
  }
  auto valid = detail::isValidJson(connection(), resultJson);
  if (!valid) return tl::unexpected(valid.error());
  if (!*valid) return fail(Errc::InvalidArgument, fmt::format("{}: result is not valid JSON", where));
  auto statement = connection().prepare(
      "INSERT INTO analysis_results (session_id, sequence_id, kind, result_json, created_utc) "
      "VALUES (?1, ?2, ?3, ?4, ?5)");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, session).bind(2, sequence).bind(3, kind).bind(4, resultJson).bind(5, utcNowIso8601());
  if (auto status = statement->run(); !status) return tl::unexpected(status.error());
  const std::int64_t id = connection().lastInsertRowId();
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return id;
}

Result<std::vector<PositionKey>> Store::completedPositions(SessionId session) const {
  constexpr std::string_view query =
      "SELECT q.ordinal, p.ordinal FROM positions p JOIN sequences q ON p.sequence_id = q.id "
      "WHERE q.session_id = ?1 AND p.status = 'complete' ORDER BY q.ordinal, p.ordinal";
  std::vector<PositionKey> keys;
  auto status = forEachRowOf(connection(), query, session, [&](const Statement& row) -> Status {
    keys.push_back(PositionKey{row.columnInt(0), row.columnInt(1)});
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return keys;
}

Result<std::vector<SessionRecord>> Store::sessions() const {
  auto statement = connection().prepare(sessionQuery(schemaVersion(), ""));
  if (!statement) return tl::unexpected(statement.error());
  std::vector<SessionRecord> records;
  auto status = forEachRow(*statement, [&](const Statement& row) -> Status {
    auto record = readSession(row);
    if (!record) return tl::unexpected(record.error());
    records.push_back(std::move(*record));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return records;
}

Result<SessionRecord> Store::session(SessionId id) const {
  auto statement = connection().prepare(sessionQuery(schemaVersion(), "WHERE s.id = ?1"));
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, id);
  auto row = statement->step();
  if (!row) return tl::unexpected(row.error());
  if (!*row) {
    auto missing = checkSession(id);
    if (!missing) return tl::unexpected(missing.error());
    return fail(Errc::NotFound, fmt::format("{}: no session {}", path(), id));
  }
  return readSession(*statement);
}

Result<SessionSummary> Store::summary(SessionId id) const {
  // One read transaction, so the counts belong to one snapshot even while a writer commits.
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Deferred);
  if (!transaction) return tl::unexpected(transaction.error());
  auto record = session(id);
  if (!record) return tl::unexpected(record.error());
  SessionSummary summary;
  summary.session = std::move(*record);
  struct Count {
    const char* sql;
    std::int64_t* into;
  };
  const Count counts[] = {
      {"SELECT count(*) FROM sequences WHERE session_id = ?1", &summary.sequences},
      {"SELECT count(*) FROM positions p JOIN sequences q ON p.sequence_id = q.id WHERE q.session_id = ?1",
       &summary.positions},
      {"SELECT count(*) FROM positions p JOIN sequences q ON p.sequence_id = q.id WHERE q.session_id = ?1 "
       "AND p.status = 'complete'",
       &summary.positionsComplete},
      {"SELECT count(*) FROM positions p JOIN sequences q ON p.sequence_id = q.id WHERE q.session_id = ?1 "
       "AND p.status = 'failed'",
       &summary.positionsFailed},
      {"SELECT count(*) FROM samples s JOIN positions p ON s.position_id = p.id JOIN sequences q "
       "ON p.sequence_id = q.id WHERE q.session_id = ?1",
       &summary.samples},
      {"SELECT count(*) FROM raw_windows w JOIN positions p ON w.position_id = p.id JOIN sequences q "
       "ON p.sequence_id = q.id WHERE q.session_id = ?1",
       &summary.rawWindows},
      {"SELECT count(*) FROM health_frames WHERE session_id = ?1", &summary.healthFrames},
      {"SELECT count(*) FROM link_counters WHERE session_id = ?1", &summary.linkCounterSnapshots},
      {"SELECT count(*) FROM clock_estimates WHERE session_id = ?1", &summary.clockEstimates},
      {"SELECT count(*) FROM events WHERE session_id = ?1", &summary.events},
      {"SELECT count(*) FROM analysis_results WHERE session_id = ?1", &summary.analysisResults},
  };
  for (const Count& count : counts) {
    auto value = countOf(connection(), count.sql, id);
    if (!value) return tl::unexpected(value.error());
    *count.into = *value;
  }
  if (schemaVersion() >= 3) {
    auto runs = countOf(connection(), "SELECT count(*) FROM analysis_runs WHERE session_id = ?1", id);
    if (!runs) return tl::unexpected(runs.error());
    summary.analysisRuns = *runs;
  }
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return summary;
}

Result<std::vector<SequenceRecord>> Store::sequenceRecords(SessionId session) const {
  constexpr std::string_view query =
      "SELECT id, session_id, ordinal, procedure_name, scanned_axis, parameters_json FROM sequences "
      "WHERE session_id = ?1 ORDER BY ordinal";
  std::vector<SequenceRecord> records;
  auto status = forEachRowOf(connection(), query, session, [&](const Statement& row) -> Status {
    SequenceRecord record;
    record.id = row.columnInt(0);
    record.info.sessionId = row.columnInt(1);
    record.info.ordinal = row.columnInt(2);
    record.info.procedureName = row.columnText(3);
    record.info.scannedAxis = row.columnText(4);
    record.info.parametersJson = row.columnText(5);
    records.push_back(std::move(record));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return records;
}

Status Store::forEachSequence(SessionId session,
                              const std::function<Status(SequenceSummary&&)>& onSequence) const {
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Deferred);
  if (!transaction) return tl::unexpected(transaction.error());
  auto records = sequenceRecords(session);  // a few rows a session: the sequences, not their positions
  if (!records) return tl::unexpected(records.error());
  auto positions = connection().prepare(
      fmt::format("SELECT {} FROM positions WHERE sequence_id = ?1 ORDER BY ordinal", kPositionColumns));
  if (!positions) return tl::unexpected(positions.error());
  // Statistics in C++ through summarize(), the function the live path uses, in sample order (the
  // same sums, bit for bit). Only the centroid columns: summarize() reads nothing else, and
  // decoding the other eleven columns was a third of reading a session (docs/figures.md).
  auto samples = connection().prepare(
      "SELECT position_id, x_px, y_px FROM samples WHERE position_id IN (SELECT id FROM positions WHERE "
      "sequence_id = ?1) ORDER BY position_id, sample_index");
  if (!samples) return tl::unexpected(samples.error());
  for (SequenceRecord& record : *records) {
    SequenceSummary summary;
    summary.sequence = std::move(record);
    std::map<PositionId, std::size_t> positionIndex;
    positions->reset();
    positions->bind(1, summary.sequence.id);
    auto status = forEachRow(*positions, [&](const Statement& row) -> Status {
      auto position = readPosition(row);
      if (!position) return tl::unexpected(position.error());
      positionIndex[position->id] = summary.positions.size();
      summary.positions.push_back(PositionSummary{std::move(*position), {}});
      return {};
    });
    if (!status) return status;
    samples->reset();
    samples->bind(1, summary.sequence.id);
    PositionId current = -1;
    std::vector<SampleRecord> buffer;  // one position's centroids
    // A damaged file (an index that disagrees with its table) can list samples of a position the
    // positions query did not return: refused, never a throw.
    auto finishPosition = [&]() -> Status {
      if (current < 0) return {};
      const auto at = positionIndex.find(current);
      if (at == positionIndex.end()) {
        return fail(Errc::Storage,
                    fmt::format("sequence {} of session {}: samples of position row {}, which the "
                                "sequence does not list: the file is damaged (PRAGMA integrity_check)",
                                summary.sequence.info.ordinal, session, current));
      }
      summary.positions[at->second].stats = summarize(buffer);
      buffer.clear();
      return {};
    };
    status = forEachRow(*samples, [&](const Statement& row) -> Status {
      const PositionId id = row.columnInt(0);
      if (id != current) {
        if (auto done = finishPosition(); !done) return done;
        current = id;
      }
      SampleRecord sample;
      sample.xPx = row.columnDouble(1);
      sample.yPx = row.columnDouble(2);
      buffer.push_back(sample);
      return {};
    });
    if (!status) return status;
    if (auto done = finishPosition(); !done) return done;
    if (auto done = onSequence(std::move(summary)); !done) return done;
  }
  return transaction->commit();
}

Result<std::vector<SessionPosition>> Store::positionsSince(SessionId session, std::int64_t first,
                                                           std::int64_t limit) const {
  if (first < 0 || limit < 0) {
    return fail(Errc::InvalidArgument,
                fmt::format("{}: session {}: positions from {} (at most {}): both must be >= 0", path(),
                            session, first, limit));
  }
  // One snapshot: the positions and their samples as of one commit of a writer.
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Deferred);
  if (!transaction) return tl::unexpected(transaction.error());
  if (auto found = checkSession(session); !found) return tl::unexpected(found.error());
  auto positions = connection().prepare(fmt::format(
      "SELECT {}, (SELECT ordinal FROM sequences WHERE id = positions.sequence_id) FROM positions WHERE "
      "sequence_id IN (SELECT id FROM sequences WHERE session_id = ?1) ORDER BY id LIMIT ?2 OFFSET ?3",
      kPositionColumns));
  if (!positions) return tl::unexpected(positions.error());
  positions->bind(1, session).bind(2, limit).bind(3, first);
  std::vector<SessionPosition> result;
  auto status = forEachRow(*positions, [&](const Statement& row) -> Status {
    auto position = readPosition(row);
    if (!position) return tl::unexpected(position.error());
    const auto index = first + static_cast<std::int64_t>(result.size());
    result.push_back(SessionPosition{index, row.columnInt(16), std::move(*position), {}});
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  auto samples =
      connection().prepare("SELECT x_px, y_px FROM samples WHERE position_id = ?1 ORDER BY sample_index");
  if (!samples) return tl::unexpected(samples.error());
  std::vector<SampleRecord> buffer;
  for (SessionPosition& p : result) {
    samples->reset();
    samples->bind(1, p.position.id);
    buffer.clear();
    status = forEachRow(*samples, [&](const Statement& row) -> Status {
      SampleRecord sample;
      sample.xPx = row.columnDouble(0);
      sample.yPx = row.columnDouble(1);
      buffer.push_back(sample);
      return {};
    });
    if (!status) return tl::unexpected(status.error());
    p.stats = summarize(buffer);
  }
  if (auto done = transaction->commit(); !done) return tl::unexpected(done.error());
  return result;
}

Result<SessionProgress> Store::progress(SessionId session) const {
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Deferred);
  if (!transaction) return tl::unexpected(transaction.error());
  if (auto found = checkSession(session); !found) return tl::unexpected(found.error());
  SessionProgress progress;
  {
    auto statement = connection().prepare(
        "SELECT count(*), coalesce(sum(status = 'complete'), 0), coalesce(sum(status = 'failed'), 0), "
        "min(started_host_ns), max(finished_host_ns) FROM positions WHERE sequence_id IN (SELECT id FROM "
        "sequences WHERE session_id = ?1)");
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, session);
    auto row = statement->step();
    if (!row) return tl::unexpected(row.error());
    if (*row) {
      progress.positions = statement->columnInt(0);
      progress.positionsComplete = statement->columnInt(1);
      progress.positionsFailed = statement->columnInt(2);
      progress.firstStartedHostNs = statement->columnOptionalInt(3);
      progress.lastFinishedHostNs = statement->columnOptionalInt(4);
    }
  }
  {
    auto samples =
        countOf(connection(),
                "SELECT count(*) FROM samples WHERE position_id IN (SELECT id FROM positions WHERE "
                "sequence_id IN (SELECT id FROM sequences WHERE session_id = ?1))",
                session);
    if (!samples) return tl::unexpected(samples.error());
    progress.samples = *samples;
  }
  {
    constexpr std::string_view query =
        "SELECT severity, count(*) FROM events WHERE session_id = ?1 GROUP BY severity";
    auto status = forEachRowOf(connection(), query, session, [&](const Statement& row) -> Status {
      const std::string severity = row.columnText(0);
      if (severity == "warning") progress.warningEvents = row.columnInt(1);
      if (severity == "error") progress.errorEvents = row.columnInt(1);
      return {};
    });
    if (!status) return tl::unexpected(status.error());
  }
  {
    // SQLite takes the bare columns of a max() aggregate from the row that holds the maximum: the
    // latest snapshot of each link, without reading every snapshot into memory.
    const std::string query = fmt::format(
        "SELECT max(id), {} FROM link_counters WHERE session_id = ?1 GROUP BY link_name ORDER BY link_name",
        linkCounterSelectList());
    auto status = forEachRowOf(connection(), query, session, [&](const Statement& row) -> Status {
      progress.linkCounters.push_back(readLinkCounters(row, 1));
      return {};
    });
    if (!status) return tl::unexpected(status.error());
  }
  if (auto done = transaction->commit(); !done) return tl::unexpected(done.error());
  return progress;
}

Result<std::vector<SampleRecord>> Store::samples(PositionId position) const {
  auto statement = connection().prepare(
      fmt::format("SELECT {} FROM samples WHERE position_id = ?1 ORDER BY sample_index", kSampleColumns));
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, position);
  std::vector<SampleRecord> samples;
  auto status = forEachRow(*statement, [&](const Statement& row) -> Status {
    samples.push_back(readSample(row, 0));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return samples;
}

Result<std::map<PositionId, SettleDecisionRecord>> Store::settleDecisions(SessionId session) const {
  constexpr std::string_view query =
      "SELECT s.position_id, s.outcome, s.frames_looked_at, s.waited_ns, s.statistic, s.noise_px "
      "FROM position_settling s JOIN positions p ON p.id = s.position_id "
      "JOIN sequences q ON q.id = p.sequence_id WHERE q.session_id = ?1 ORDER BY s.position_id";
  std::map<PositionId, SettleDecisionRecord> out;
  auto status = forEachRowOf(connection(), query, session, [&](const Statement& row) -> Status {
    auto outcome = parseSettleOutcome(row.columnText(1));
    if (!outcome) return tl::unexpected(outcome.error());
    SettleDecisionRecord d;
    d.outcome = *outcome;
    d.framesLookedAt = row.columnInt(2);
    d.waitedNs = row.columnInt(3);
    d.statistic = row.columnOptionalDouble(4);
    d.noisePx = row.columnOptionalDouble(5);
    out.emplace(row.columnInt(0), d);
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return out;
}

Result<std::vector<WindowRecord>> Store::windows(PositionId position) const {
  constexpr std::string_view query =
      "SELECT frame_counter, star_index, col0, row0, width_px, height_px, pixels_u16le FROM raw_windows "
      "WHERE position_id = ?1 ORDER BY id";
  std::vector<WindowRecord> windows;
  auto status = forEachRowOf(connection(), query, position, [&](const Statement& row) -> Status {
    WindowRecord w;
    w.frameCounter = static_cast<std::uint32_t>(row.columnInt(0));
    w.starIndex = static_cast<std::uint8_t>(row.columnInt(1));
    w.col0 = static_cast<std::uint16_t>(row.columnInt(2));
    w.row0 = static_cast<std::uint16_t>(row.columnInt(3));
    w.width = static_cast<std::uint8_t>(row.columnInt(4));
    w.height = static_cast<std::uint8_t>(row.columnInt(5));
    const std::vector<std::uint8_t> bytes = row.columnBlob(6);
    w.pixels.resize(bytes.size() / 2);
    for (std::size_t i = 0; i < w.pixels.size(); ++i) {
      w.pixels[i] = static_cast<std::uint16_t>(bytes[2 * i] | (bytes[2 * i + 1] << 8));
    }
    windows.push_back(std::move(w));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return windows;
}

Result<std::vector<HealthRecord>> Store::health(PositionId position) const {
  constexpr std::string_view query =
      "SELECT host_time_ns, sensor_time_us, temperature_centi_c, sensor_status, frames_dropped_on_board "
      "FROM health_frames WHERE position_id = ?1 ORDER BY host_time_ns, id";
  std::vector<HealthRecord> health;
  auto status = forEachRowOf(connection(), query, position, [&](const Statement& row) -> Status {
    health.push_back(HealthRecord{row.columnInt(0), static_cast<std::uint64_t>(row.columnInt(1)),
                                  static_cast<std::int16_t>(row.columnInt(2)),
                                  static_cast<std::uint16_t>(row.columnInt(3)),
                                  static_cast<std::uint32_t>(row.columnInt(4))});
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return health;
}

Result<std::optional<LinkCountersRecord>> Store::lastLinkCounters(PositionId position) const {
  const std::string query = fmt::format(
      "SELECT {} FROM link_counters WHERE position_id = ?1 ORDER BY host_time_ns DESC, id DESC LIMIT 1",
      linkCounterSelectList());
  std::optional<LinkCountersRecord> last;
  auto status = forEachRowOf(connection(), query, position, [&](const Statement& row) -> Status {
    last = readLinkCounters(row, 0);
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return last;
}

Result<std::optional<ClockEstimateRecord>> Store::lastClockEstimate(PositionId position) const {
  constexpr std::string_view query =
      "SELECT host_time_ns, offset_ns, drift_ppm, samples, residual_std_ns, valid FROM clock_estimates "
      "WHERE position_id = ?1 ORDER BY host_time_ns DESC, id DESC LIMIT 1";
  std::optional<ClockEstimateRecord> last;
  auto status = forEachRowOf(connection(), query, position, [&](const Statement& row) -> Status {
    last = ClockEstimateRecord{row.columnInt(0),    row.columnDouble(1),
                               row.columnDouble(2), static_cast<std::uint64_t>(row.columnInt(3)),
                               row.columnDouble(4), row.columnInt(5) != 0};
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return last;
}

Result<std::vector<StoredEvent>> Store::events(SessionId session) const {
  constexpr std::string_view query =
      "SELECT id, position_id, host_time_ns, severity, kind, device, message, action FROM events "
      "WHERE session_id = ?1 ORDER BY host_time_ns, id";
  std::vector<StoredEvent> events;
  auto status = forEachRowOf(connection(), query, session, [&](const Statement& row) -> Status {
    StoredEvent e;
    e.id = row.columnInt(0);
    e.positionId = row.columnOptionalInt(1);
    e.event.hostTimeNs = row.columnInt(2);
    auto severity = parseSeverity(row.columnText(3));
    if (!severity) return tl::unexpected(severity.error());
    e.event.severity = *severity;
    e.event.kind = row.columnText(4);
    e.event.device = row.columnText(5);
    e.event.message = row.columnText(6);
    auto action = parseEventAction(row.columnText(7));
    if (!action) return tl::unexpected(action.error());
    e.event.action = *action;
    events.push_back(std::move(e));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return events;
}

Result<std::vector<AnalysisResultRecord>> Store::analysisResults(SessionId session) const {
  constexpr std::string_view query =
      "SELECT id, sequence_id, kind, result_json, created_utc FROM analysis_results WHERE session_id = ?1 "
      "ORDER BY id";
  std::vector<AnalysisResultRecord> results;
  auto status = forEachRowOf(connection(), query, session, [&](const Statement& row) -> Status {
    results.push_back(AnalysisResultRecord{row.columnInt(0), row.columnOptionalInt(1), row.columnText(2),
                                           row.columnText(3), row.columnText(4)});
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return results;
}

Result<std::string> Store::integrityCheck() const {
  auto statement = connection().prepare("PRAGMA integrity_check");
  if (!statement) return tl::unexpected(statement.error());
  std::string report;
  auto status = forEachRow(*statement, [&](const Statement& row) -> Status {
    if (!report.empty()) report += '\n';
    report += row.columnText(0);
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return report;
}

}  // namespace sb::db
