#include "db/session_writer.h"

#include <fmt/format.h>
#include <pthread.h>

#include <array>
#include <cmath>
#include <condition_variable>
#include <deque>
#include <limits>
#include <mutex>
#include <span>
#include <thread>
#include <unordered_set>
#include <variant>

#include "db/link_counter_columns.h"
#include "lease.h"
#include "schema.h"
#include "sqlite.h"

namespace sb::db {
namespace {

using sqlite::Statement;
using Item = std::variant<PositionBatch, SessionBatch>;

constexpr auto kMaxStorable = static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
constexpr int kSampleColumns = 14;
// Largest first; the last must be 1 (any count is a sum of these, taken greedily).
constexpr std::array<int, 3> kSampleRowsPerInsert = {16, 4, 1};

// The statements the writer thread reuses for every batch, prepared once at open().
struct Statements {
  Statement sequenceSession;
  Statement findPosition;
  Statement insertPosition;
  Statement updatePosition;
  Statement deleteSamples;
  Statement deleteWindows;
  Statement deleteSettle;
  Statement upsertSettle;
  // Samples inserted 16, 4 or 1 rows a statement: a step a row was most of a position's rows.
  std::array<Statement, 3> insertSamples;
  Statement insertWindow;
  Statement insertHealth;
  Statement insertEvent;
  Statement insertCounters;
  Statement insertClock;
};

// The counters' parameters follow session_id, position_id, host_time_ns and link_name (?1-?4).
constexpr int kFirstCounterParameter = 5;

std::string insertCountersSql() {
  std::string sql = fmt::format(
      "INSERT INTO link_counters (session_id, position_id, host_time_ns, link_name, {}) VALUES (?1",
      linkCounterColumnList());
  const int last = kFirstCounterParameter + static_cast<int>(kLinkCounterColumns.size()) - 1;
  for (int parameter = 2; parameter <= last; ++parameter) sql += fmt::format(", ?{}", parameter);
  return sql + ")";
}

Result<Statements> prepareAll(sqlite::Connection& c) {
  Statements s;
  struct Entry {
    Statement* into;
    std::string_view sql;
  };
  const std::string insertCounters = insertCountersSql();
  const Entry entries[] = {
      {&s.sequenceSession, "SELECT session_id FROM sequences WHERE id = ?1"},
      {&s.findPosition, "SELECT id, status FROM positions WHERE sequence_id = ?1 AND ordinal = ?2"},
      // A new position (the usual case) is inserted without a look-up first; only when the
      // ordinal is already stored (no row inserted) does the writer look at it. Not RETURNING:
      // SQLite buffers its rows in a temporary table, which cost more than the look-up saved.
      {&s.insertPosition,
       "INSERT INTO positions (sequence_id, ordinal, commanded_outer_deg, commanded_inner_deg, "
       "readback_outer_deg, "
       "readback_inner_deg, star_magnitude, star_band_lo_nm, star_band_hi_nm, star_status_bits, "
       "settle_time_ns, "
       "started_host_ns, finished_host_ns, status, attempts) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15) "
       "ON CONFLICT (sequence_id, ordinal) DO NOTHING"},
      {&s.updatePosition,
       "UPDATE positions SET commanded_outer_deg = ?3, commanded_inner_deg = ?4, readback_outer_deg = ?5, "
       "readback_inner_deg = ?6, star_magnitude = ?7, star_band_lo_nm = ?8, star_band_hi_nm = ?9, "
       "star_status_bits = ?10, settle_time_ns = ?11, started_host_ns = ?12, finished_host_ns = ?13, "
       "status = ?14, attempts = ?15 WHERE sequence_id = ?1 AND ordinal = ?2"},
      {&s.deleteSamples, "DELETE FROM samples WHERE position_id = ?1"},
      {&s.deleteWindows, "DELETE FROM raw_windows WHERE position_id = ?1"},
      {&s.deleteSettle, "DELETE FROM position_settling WHERE position_id = ?1"},
      {&s.upsertSettle,
       "INSERT OR REPLACE INTO position_settling (position_id, outcome, frames_looked_at, waited_ns, "
       "statistic, noise_px) VALUES (?1, ?2, ?3, ?4, ?5, ?6)"},
      {&s.insertWindow,
       "INSERT INTO raw_windows (position_id, frame_counter, star_index, col0, row0, width_px, height_px, "
       "pixels_u16le) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)"},
      {&s.insertHealth,
       "INSERT INTO health_frames (session_id, position_id, host_time_ns, sensor_time_us, "
       "temperature_centi_c, "
       "sensor_status, frames_dropped_on_board) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)"},
      {&s.insertEvent,
       "INSERT INTO events (session_id, position_id, host_time_ns, severity, kind, device, message, action) "
       "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)"},
      {&s.insertCounters, insertCounters},
      {&s.insertClock,
       "INSERT INTO clock_estimates (session_id, position_id, host_time_ns, offset_ns, drift_ppm, samples, "
       "residual_std_ns, valid) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8)"},
  };
  for (const Entry& entry : entries) {
    auto statement = c.prepare(entry.sql);
    if (!statement) return tl::unexpected(statement.error());
    *entry.into = std::move(*statement);
  }
  for (std::size_t i = 0; i < kSampleRowsPerInsert.size(); ++i) {
    std::string sql =
        "INSERT INTO samples (position_id, sample_index, frame_counter, sensor_time_us, host_time_ns, "
        "exposure_us, sensor_status, star_count, x_px, y_px, grey_sum, peak, pixel_count, flags) VALUES ";
    for (int row = 0; row < kSampleRowsPerInsert[i]; ++row) {
      sql += row == 0 ? "(" : ", (";
      for (int column = 1; column <= kSampleColumns; ++column) {
        sql += fmt::format("{}?{}", column == 1 ? "" : ", ", row * kSampleColumns + column);
      }
      sql += ")";
    }
    auto statement = c.prepare(sql);
    if (!statement) return tl::unexpected(statement.error());
    s.insertSamples[i] = std::move(*statement);
  }
  return s;
}

// One sample's columns from parameter `first` on.
void bindSample(Statement& q, int first, PositionId id, const SampleRecord& x) {
  q.bind(first, id).bind(first + 1, x.index).bind(first + 2, x.frameCounter).bind(first + 3, x.sensorTimeUs);
  q.bind(first + 4, x.hostTimeNs).bind(first + 5, x.exposureUs).bind(first + 6, x.sensorStatus);
  q.bind(first + 7, x.starCount).bind(first + 8, x.xPx).bind(first + 9, x.yPx).bind(first + 10, x.greySum);
  q.bind(first + 11, x.peak).bind(first + 12, x.pixelCount).bind(first + 13, x.flags);
}

Status invalid(const std::string& where, std::string_view what) {
  return fail(Errc::InvalidArgument, fmt::format("{}: {}; nothing queued", where, what));
}

bool finiteOrAbsent(const std::optional<double>& value) {
  return !value || std::isfinite(*value);
}

// The checks of writePosition / writeSessionRecords. They return what is wrong, and the caller
// adds where: the file, session and position text is then only formatted for a refused batch,
// not for every position of a run.
using Problem = std::optional<std::string>;

Problem problemInShared(const std::vector<HealthRecord>& health,
                        const std::vector<LinkCountersRecord>& counters,
                        const std::vector<ClockEstimateRecord>& clocks) {
  for (std::size_t i = 0; i < health.size(); ++i) {
    if (health[i].sensorTimeUs > kMaxStorable)
      return fmt::format("health frame {}: sensor time beyond 2^63 us", i);
  }
  for (std::size_t i = 0; i < counters.size(); ++i) {
    const LinkCountersRecord& c = counters[i];
    for (const LinkCounterColumn& column : kLinkCounterColumns) {
      if (c.*column.member > kMaxStorable) {
        return fmt::format("link counters {}: {} beyond 2^63", i, column.name);
      }
    }
  }
  for (std::size_t i = 0; i < clocks.size(); ++i) {
    const ClockEstimateRecord& c = clocks[i];
    if (!std::isfinite(c.offsetNs) || !std::isfinite(c.driftPpm) || !std::isfinite(c.residualStdNs)) {
      return fmt::format("clock estimate {}: offset, drift or residual is not finite", i);
    }
    if (c.samples > kMaxStorable) return fmt::format("clock estimate {}: sample count beyond 2^63", i);
  }
  return std::nullopt;
}

Problem problemIn(const PositionBatch& batch) {
  const PositionRecord& p = batch.position;
  if (!std::isfinite(p.commandedOuterDeg) || !std::isfinite(p.commandedInnerDeg)) {
    return "commanded angle is not finite";
  }
  if (!finiteOrAbsent(p.readbackOuterDeg) || !finiteOrAbsent(p.readbackInnerDeg)) {
    return "read-back angle is not finite";
  }
  if (!finiteOrAbsent(p.starMagnitude)) return "star magnitude is not finite";
  if (p.attempts < 1) return fmt::format("attempt count {} is below 1", p.attempts);
  if (p.settleTimeNs < 0) return fmt::format("settle time {} ns is negative", p.settleTimeNs);
  if (const auto& d = batch.settle) {
    if (d->framesLookedAt < 0 || d->waitedNs < 0)
      return "settle decision: frames looked at or time waited is negative";
    if (!finiteOrAbsent(d->statistic) || !finiteOrAbsent(d->noisePx))
      return "settle decision: statistic or noise is not finite";
  }
  if (p.status == PositionStatus::Complete && batch.samples.empty())
    return "a complete position without samples";
  for (std::size_t i = 0; i < batch.samples.size(); ++i) {
    const SampleRecord& s = batch.samples[i];
    if (!std::isfinite(s.xPx) || !std::isfinite(s.yPx)) {
      return fmt::format("sample {}: x_px or y_px is not finite", s.index);
    }
    if (i > 0 && s.index <= batch.samples[i - 1].index) {
      return fmt::format("sample index {} after {}: indices must increase", s.index,
                         batch.samples[i - 1].index);
    }
    if (s.sensorTimeUs > kMaxStorable) return fmt::format("sample {}: sensor time beyond 2^63 us", s.index);
  }
  for (std::size_t i = 0; i < batch.windows.size(); ++i) {
    const WindowRecord& w = batch.windows[i];
    if (w.width < 1 || w.height < 1) return fmt::format("raw window {}: empty size", i);
    if (w.pixels.size() != std::size_t{w.width} * w.height) {
      return fmt::format("raw window {}: {} pixels for {} x {}", i, w.pixels.size(), w.width, w.height);
    }
  }
  return problemInShared(batch.health, batch.linkCounters, batch.clockEstimates);
}

// What a batch adds to a transaction, for the bound of a group.
std::size_t rowsOf(const Item& item) {
  const auto shared = [](const auto& b) {
    return b.health.size() + b.events.size() + b.linkCounters.size() + b.clockEstimates.size();
  };
  if (const auto* position = std::get_if<PositionBatch>(&item)) {
    return 1 + position->samples.size() + position->windows.size() + shared(*position);
  }
  return shared(std::get<SessionBatch>(item));
}

// What the writer thread did with one group, applied to the shared state under the mutex.
struct GroupOutcome {
  std::size_t batchesCommitted = 0;  // a prefix of the group
  std::int64_t positions = 0;
  std::int64_t samples = 0;
  std::int64_t transactions = 0;
  std::optional<Error> error;  // of the batch after the committed prefix

  void add(const Item& item) {
    ++batchesCommitted;
    if (const auto* position = std::get_if<PositionBatch>(&item)) {
      ++positions;
      samples += static_cast<std::int64_t>(position->samples.size());
    }
  }
};

}  // namespace

struct SessionWriter::Impl {
  std::string path;
  SessionId session = 0;
  WriterOptions options;
  sqlite::Connection connection;  // the writer thread's only, once it runs
  Statements statements;
  std::unordered_set<SequenceId> sequencesOfThisSession;  // checked once, the writer thread's
  std::vector<std::uint8_t> windowBytes;                  // reused for every raw window

  mutable std::mutex mutex;
  std::condition_variable notEmpty;
  std::condition_variable notFull;
  std::condition_variable progressed;
  std::deque<Item> queue;
  std::uint64_t enqueued = 0;
  std::uint64_t finished = 0;  // committed, failed or dropped
  bool stopping = false;
  bool closed = false;
  std::optional<Error> error;  // the first writer-thread failure; the writer is broken from then on
  std::uint64_t dropped = 0;
  // The largest flush target being waited for: the writer thread wakes a flusher only when it is
  // reached, not after every commit (that ping-pong halved the insert rate).
  std::uint64_t flushTarget = 0;
  WriterStats stats;
  std::thread thread;

  Status brokenStatus() const {  // with mutex held
    std::string message = error->message;
    if (dropped > 0) message += fmt::format(" ({} batches queued after it were not written)", dropped);
    return fail(error->code, std::move(message));
  }

  std::string where(const PositionRecord& p) const {
    return fmt::format("{}: session {} sequence id {} position {}", path, session, p.sequenceId, p.ordinal);
  }

  Status insertShared(std::optional<PositionId> position, const std::vector<HealthRecord>& health,
                      const std::vector<EventRecord>& events, const std::vector<LinkCountersRecord>& counters,
                      const std::vector<ClockEstimateRecord>& clocks) {
    Statements& s = statements;
    for (const HealthRecord& h : health) {
      s.insertHealth.bind(1, session).bind(2, position).bind(3, h.hostTimeNs).bind(4, h.sensorTimeUs);
      s.insertHealth.bind(5, h.temperatureCentiC).bind(6, h.status).bind(7, h.framesDroppedOnBoard);
      if (auto status = s.insertHealth.run(); !status) return status;
    }
    for (const EventRecord& e : events) {
      s.insertEvent.bind(1, session).bind(2, position).bind(3, e.hostTimeNs).bind(4, toString(e.severity));
      s.insertEvent.bind(5, e.kind).bind(6, e.device).bind(7, e.message).bind(8, toString(e.action));
      if (auto status = s.insertEvent.run(); !status) return status;
    }
    for (const LinkCountersRecord& c : counters) {
      Statement& q = s.insertCounters;
      q.bind(1, session).bind(2, position).bind(3, c.hostTimeNs).bind(4, c.linkName);
      int parameter = kFirstCounterParameter;
      for (const LinkCounterColumn& column : kLinkCounterColumns) q.bind(parameter++, c.*column.member);
      if (auto status = q.run(); !status) return status;
    }
    for (const ClockEstimateRecord& c : clocks) {
      Statement& q = s.insertClock;
      q.bind(1, session).bind(2, position).bind(3, c.hostTimeNs).bind(4, c.offsetNs).bind(5, c.driftPpm);
      q.bind(6, c.samples).bind(7, c.residualStdNs).bind(8, c.valid ? 1 : 0);
      if (auto status = q.run(); !status) return status;
    }
    return {};
  }

  // The owner check once per sequence: a sequence never changes session and is never deleted
  // (the foreign key on positions would refuse a position of a vanished one anyway).
  Status checkSequence(const PositionRecord& p) {
    if (sequencesOfThisSession.contains(p.sequenceId)) return {};
    Statement& q = statements.sequenceSession;
    q.bind(1, p.sequenceId);
    auto row = q.step();
    if (!row) return tl::unexpected(row.error());
    const std::optional<SessionId> owner = *row ? std::optional<SessionId>(q.columnInt(0)) : std::nullopt;
    q.reset();
    if (!owner)
      return fail(Errc::NotFound, fmt::format("{}: no such sequence; position not written", where(p)));
    if (*owner != session) {
      return fail(
          Errc::InvalidArgument,
          fmt::format("{}: the sequence belongs to session {}; position not written", where(p), *owner));
    }
    sequencesOfThisSession.insert(p.sequenceId);
    return {};
  }

  static void bindPosition(Statement& write, const PositionRecord& p) {
    write.bind(1, p.sequenceId).bind(2, p.ordinal).bind(3, p.commandedOuterDeg).bind(4, p.commandedInnerDeg);
    write.bind(5, p.readbackOuterDeg).bind(6, p.readbackInnerDeg).bind(7, p.starMagnitude);
    write.bind(8, p.starBandLoNm).bind(9, p.starBandHiNm).bind(10, p.starStatusBits);
    write.bind(11, p.settleTimeNs).bind(12, p.startedHostNs).bind(13, p.finishedHostNs);
    write.bind(14, toString(p.status)).bind(15, p.attempts);
  }

  // The position row: inserted, or a stored failed attempt replaced in place. Returns its id.
  Result<PositionId> writePositionRow(const PositionRecord& p) {
    Statements& s = statements;
    bindPosition(s.insertPosition, p);
    if (auto status = s.insertPosition.run(); !status) return tl::unexpected(status.error());
    if (connection.changes() == 1) return connection.lastInsertRowId();

    s.findPosition.bind(1, p.sequenceId).bind(2, p.ordinal);
    auto row = s.findPosition.step();
    if (!row) return tl::unexpected(row.error());
    if (!*row) {
      s.findPosition.reset();
      return fail(Errc::Storage,
                  fmt::format("{}: the insert met a stored position the look-up does not find; "
                              "position not written",
                              where(p)));
    }
    const PositionId existing = s.findPosition.columnInt(0);
    const std::string existingStatus = s.findPosition.columnText(1);
    s.findPosition.reset();
    // A complete position is final; a failed one is measured again on resume and replaced in
    // place, keeping its id so that the events logged against the failed attempt stay linked.
    if (existingStatus == "complete") {
      return fail(Errc::InvalidArgument,
                  fmt::format("{}: duplicate position ordinal: already stored complete; the stored position "
                              "is kept and this one is not written",
                              where(p)));
    }
    for (Statement* remove : {&s.deleteSamples, &s.deleteWindows, &s.deleteSettle}) {
      remove->bind(1, existing);
      if (auto status = remove->run(); !status) return tl::unexpected(status.error());
    }
    bindPosition(s.updatePosition, p);
    if (auto status = s.updatePosition.run(); !status) return tl::unexpected(status.error());
    return existing;
  }

  // One position's rows, inside the caller's transaction.
  Status writePositionRows(const PositionBatch& batch) {
    const PositionRecord& p = batch.position;
    Statements& s = statements;
    if (auto status = checkSequence(p); !status) return status;
    auto position = writePositionRow(p);
    if (!position) return tl::unexpected(position.error());
    const PositionId id = *position;
    if (const auto& d = batch.settle) {
      Statement& q = s.upsertSettle;
      q.bind(1, id).bind(2, toString(d->outcome)).bind(3, d->framesLookedAt).bind(4, d->waitedNs);
      q.bind(5, d->statistic).bind(6, d->noisePx);
      if (auto status = q.run(); !status) return status;
    }

    std::span<const SampleRecord> samples(batch.samples);
    for (std::size_t i = 0; i < kSampleRowsPerInsert.size(); ++i) {
      const auto rows = static_cast<std::size_t>(kSampleRowsPerInsert[i]);
      for (; samples.size() >= rows; samples = samples.subspan(rows)) {
        Statement& q = s.insertSamples[i];
        for (std::size_t row = 0; row < rows; ++row) {
          bindSample(q, static_cast<int>(row) * kSampleColumns + 1, id, samples[row]);
        }
        if (auto status = q.run(); !status) return status;
      }
    }
    for (const WindowRecord& w : batch.windows) {
      windowBytes.resize(w.pixels.size() * 2);
      for (std::size_t i = 0; i < w.pixels.size(); ++i) {
        windowBytes[2 * i] = static_cast<std::uint8_t>(w.pixels[i] & 0xff);
        windowBytes[2 * i + 1] = static_cast<std::uint8_t>(w.pixels[i] >> 8);
      }
      Statement& q = s.insertWindow;
      q.bind(1, id).bind(2, w.frameCounter).bind(3, w.starIndex).bind(4, w.col0).bind(5, w.row0);
      q.bind(6, w.width).bind(7, w.height).bindBlob(8, windowBytes);
      if (auto status = q.run(); !status) return status;
    }
    return insertShared(id, batch.health, batch.events, batch.linkCounters, batch.clockEstimates);
  }

  Status writeRows(const Item& item) {
    if (const auto* position = std::get_if<PositionBatch>(&item)) return writePositionRows(*position);
    const SessionBatch& loose = std::get<SessionBatch>(item);
    return insertShared(std::nullopt, loose.health, loose.events, loose.linkCounters, loose.clockEstimates);
  }

  // The batches in ONE transaction: all of them are committed, or none. `written` counts the
  // batches whose rows went in before a failure (items.size() when COMMIT itself failed).
  Status commitTogether(std::span<const Item> items, std::size_t& written) {
    written = 0;
    auto transaction = sqlite::Transaction::begin(connection, sqlite::Transaction::Kind::Immediate);
    if (!transaction) return tl::unexpected(transaction.error());
    for (const Item& item : items) {
      if (auto status = writeRows(item); !status) return status;  // rolled back by the destructor
      ++written;
    }
    return transaction->commit();
  }

  GroupOutcome commitGroup(std::span<const Item> group) {
    GroupOutcome outcome;
    std::size_t written = 0;
    Status together = commitTogether(group, written);
    if (together) {
      for (const Item& item : group) outcome.add(item);
      outcome.transactions = 1;
      return outcome;
    }
    if (written == 0) {  // BEGIN or the first batch failed: there is nothing before it to keep
      outcome.error = together.error();
      return outcome;
    }
    // Something in the group failed and all of it was rolled back. Commit it again a batch per
    // transaction, as lone batches: those before the failing one are stored, the failing one is
    // the error, nothing after it is written. Rather than a savepoint per batch: SQLite may roll
    // back the whole transaction by itself (disk full, I/O error, out of memory) and COMMIT itself
    // may fail, and a savepoint would keep the earlier batches in neither case; this one path
    // covers them all and costs nothing while nothing fails.
    for (const Item& item : group) {
      if (auto status = commitTogether(std::span<const Item>(&item, 1), written); !status) {
        outcome.error = status.error();
        return outcome;
      }
      outcome.add(item);
      ++outcome.transactions;
    }
    // The group failed together but not batch by batch (a failure of the moment, such as a
    // full disk that has room again): everything is stored.
    return outcome;
  }

  // With mutex held: what is queued now, up to the group's bounds. Never waits for more.
  void takeGroup(std::vector<Item>& group) {
    group.clear();
    std::size_t rows = 0;
    while (!queue.empty() && group.size() < options.maxGroupBatches) {
      const std::size_t next = rowsOf(queue.front());
      if (!group.empty() && rows + next > options.maxGroupRows) break;
      rows += next;
      group.push_back(std::move(queue.front()));
      queue.pop_front();
    }
  }

  // The writer thread.
  void run() {
    // Named for top and perf (15 characters at most).
    pthread_setname_np(pthread_self(), "sb-writer");
    std::vector<Item> group;
    std::unique_lock lock(mutex);
    for (;;) {
      notEmpty.wait(lock, [&] { return !queue.empty() || stopping; });
      if (queue.empty()) return;  // stopping and drained
      if (error) {
        dropped += queue.size();
        finished += queue.size();
        queue.clear();
        notFull.notify_all();
        notifyFlushers();
        continue;
      }
      takeGroup(group);
      notFull.notify_all();
      lock.unlock();
      const GroupOutcome outcome = commitGroup(group);
      lock.lock();
      stats.positionsCommitted += outcome.positions;
      stats.samplesCommitted += outcome.samples;
      stats.transactionsCommitted += outcome.transactions;
      if (outcome.error) {
        error = outcome.error;
        dropped += group.size() - outcome.batchesCommitted - 1;
      }
      finished += group.size();
      notifyFlushers();
    }
  }

  void notifyFlushers() {  // with mutex held
    if (flushTarget != 0 && (finished >= flushTarget || error)) progressed.notify_all();
  }

  Status enqueue(Item item) {
    std::unique_lock lock(mutex);
    if (closed) return fail(Errc::Storage, fmt::format("{}: session writer is closed", path));
    if (error) return brokenStatus();
    notFull.wait(lock, [&] { return queue.size() < options.queueCapacity || error.has_value(); });
    if (error) return brokenStatus();
    const bool wasEmpty = queue.empty();
    queue.push_back(std::move(item));
    ++enqueued;
    stats.maxQueued = std::max(stats.maxQueued, queue.size());
    // The writer thread only sleeps on an empty queue.
    if (wasEmpty) notEmpty.notify_one();
    return {};
  }

  Status flush() {
    std::unique_lock lock(mutex);
    const std::uint64_t target = enqueued;
    flushTarget = std::max(flushTarget, target);
    progressed.wait(lock, [&] { return finished >= target || error.has_value(); });
    if (finished >= flushTarget) flushTarget = 0;
    if (error) return brokenStatus();
    return {};
  }
};

Status WriterOptions::validate() const {
  if (queueCapacity < 1)
    return fail(Errc::InvalidArgument, "session writer: queue capacity must be at least 1");
  if (maxGroupBatches < 1 || maxGroupRows < 1)
    return fail(Errc::InvalidArgument,
                "session writer: a group commit must allow at least 1 batch and 1 row");
  return {};
}

SessionWriter::SessionWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

Result<std::unique_ptr<SessionWriter>> SessionWriter::open(const std::filesystem::path& path,
                                                           SessionId session, WriterOptions options) {
  if (auto status = options.validate(); !status) return tl::unexpected(status.error());
  // No mutex around every SQLite call (20 % of the writer thread in the binds alone): the
  // connection is used here, then only by the writer thread, never by two threads at once.
  auto connection =
      schema::openConnection(path, OpenMode::OpenExisting, schema::Access::ReadWrite, SQLITE_OPEN_NOMUTEX);
  if (!connection) return tl::unexpected(connection.error());
  {
    auto statement = connection->prepare("SELECT status FROM sessions WHERE id = ?1");
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, session);
    auto row = statement->step();
    if (!row) return tl::unexpected(row.error());
    if (!*row)
      return fail(Errc::NotFound, fmt::format("{}: no session {} to write to", path.string(), session));
  }
  {
    // One writer per session: the lease (Store::createSession / claimSession) must be ours.
    auto statement = connection->prepare(
        "SELECT pid, host, started_utc, process_start FROM session_leases WHERE session_id = ?1");
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, session);
    auto row = statement->step();
    if (!row) return tl::unexpected(row.error());
    if (*row) {
      const SessionLease holder{statement->columnInt(0), statement->columnText(1), statement->columnText(2),
                                statement->columnText(3)};
      if (!lease::isThisProcess(holder)) {
        return fail(Errc::Storage, fmt::format("{}: session {} is being written by {}; not touched",
                                               path.string(), session, lease::describe(holder)));
      }
    }
  }
  auto statements = prepareAll(*connection);
  if (!statements) return tl::unexpected(statements.error());
  auto impl = std::make_unique<Impl>();
  impl->path = path.string();
  impl->session = session;
  impl->options = options;
  impl->connection = std::move(*connection);
  impl->statements = std::move(*statements);
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->run(); });
  return std::unique_ptr<SessionWriter>(new SessionWriter(std::move(impl)));
}

SessionWriter::~SessionWriter() {
  (void)close();
}

Status SessionWriter::writePosition(PositionBatch batch) {
  if (auto problem = problemIn(batch)) return invalid(impl_->where(batch.position), *problem);
  return impl_->enqueue(std::move(batch));
}

Status SessionWriter::writeSessionRecords(SessionBatch batch) {
  if (auto problem = problemInShared(batch.health, batch.linkCounters, batch.clockEstimates)) {
    return invalid(fmt::format("{}: session {} records", impl_->path, impl_->session), *problem);
  }
  return impl_->enqueue(std::move(batch));
}

Status SessionWriter::flush() {
  return impl_->flush();
}

Status SessionWriter::close() {
  Status status = impl_->flush();
  {
    std::lock_guard lock(impl_->mutex);
    impl_->closed = true;
    impl_->stopping = true;
  }
  impl_->notEmpty.notify_all();
  if (impl_->thread.joinable()) impl_->thread.join();
  return status;
}

WriterStats SessionWriter::stats() const {
  std::lock_guard lock(impl_->mutex);
  return impl_->stats;
}

SessionId SessionWriter::session() const {
  return impl_->session;
}

}  // namespace sb::db
