#include "schema.h"

#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <optional>
#include <system_error>
#include <thread>

#include "migration_runner.h"

namespace sb::db::schema {
namespace {

// Long enough for a reader's snapshot or a checkpoint to finish, short enough that a second
// writer on the same file is reported rather than waited on for ever.
constexpr int kBusyTimeoutMs = 5000;

// v1: the first schema. Every column is documented in docs/store.md; keep the two in step.
constexpr const char* kSchemaV1 = R"sql(
CREATE TABLE sessions (
  id INTEGER PRIMARY KEY,
  campaign_file_name TEXT NOT NULL,
  campaign_text TEXT NOT NULL,
  campaign_sha256 TEXT NOT NULL,
  bench_file_name TEXT NOT NULL,
  bench_text TEXT NOT NULL,
  bench_sha256 TEXT NOT NULL,
  software_version TEXT NOT NULL,
  turntable_idn TEXT NOT NULL,
  star_simulator_idn TEXT NOT NULL,
  sensor_model TEXT NOT NULL,
  sensor_serial TEXT NOT NULL,
  sensor_frame_rate_hz REAL NOT NULL,
  sensor_exposure_us INTEGER NOT NULL,
  operator_name TEXT NOT NULL,
  notes TEXT NOT NULL,
  started_utc TEXT NOT NULL,
  ended_utc TEXT,
  status TEXT NOT NULL CHECK (status IN ('running', 'completed', 'aborted', 'failed', 'paused')),
  status_reason TEXT NOT NULL DEFAULT ''
);

CREATE TABLE sequences (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  ordinal INTEGER NOT NULL,
  procedure_name TEXT NOT NULL,
  scanned_axis TEXT NOT NULL CHECK (scanned_axis IN ('outer', 'inner', 'both', 'none')),
  parameters_json TEXT NOT NULL CHECK (json_valid(parameters_json)),
  UNIQUE (session_id, ordinal)
);

CREATE TABLE positions (
  id INTEGER PRIMARY KEY,
  sequence_id INTEGER NOT NULL REFERENCES sequences(id),
  ordinal INTEGER NOT NULL,
  commanded_outer_deg REAL NOT NULL,
  commanded_inner_deg REAL NOT NULL,
  readback_outer_deg REAL,
  readback_inner_deg REAL,
  star_magnitude REAL,
  star_band_lo_nm INTEGER,
  star_band_hi_nm INTEGER,
  star_status_bits INTEGER,
  settle_time_ns INTEGER NOT NULL,
  started_host_ns INTEGER NOT NULL,
  finished_host_ns INTEGER NOT NULL,
  status TEXT NOT NULL CHECK (status IN ('complete', 'failed')),
  attempts INTEGER NOT NULL CHECK (attempts >= 1),
  UNIQUE (sequence_id, ordinal)
);

CREATE TABLE samples (
  position_id INTEGER NOT NULL REFERENCES positions(id),
  sample_index INTEGER NOT NULL,
  frame_counter INTEGER NOT NULL,
  sensor_time_us INTEGER NOT NULL,
  host_time_ns INTEGER NOT NULL,
  exposure_us INTEGER NOT NULL,
  sensor_status INTEGER NOT NULL,
  star_count INTEGER NOT NULL,
  x_px REAL NOT NULL,
  y_px REAL NOT NULL,
  grey_sum INTEGER NOT NULL,
  peak INTEGER NOT NULL,
  pixel_count INTEGER NOT NULL,
  flags INTEGER NOT NULL,
  PRIMARY KEY (position_id, sample_index)
) WITHOUT ROWID;

CREATE TABLE raw_windows (
  id INTEGER PRIMARY KEY,
  position_id INTEGER NOT NULL REFERENCES positions(id),
  frame_counter INTEGER NOT NULL,
  star_index INTEGER NOT NULL,
  col0 INTEGER NOT NULL,
  row0 INTEGER NOT NULL,
  width_px INTEGER NOT NULL CHECK (width_px >= 1),
  height_px INTEGER NOT NULL CHECK (height_px >= 1),
  pixels_u16le BLOB NOT NULL CHECK (length(pixels_u16le) = 2 * width_px * height_px)
);
CREATE INDEX raw_windows_by_position ON raw_windows(position_id);

CREATE TABLE health_frames (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  sensor_time_us INTEGER NOT NULL,
  temperature_centi_c INTEGER NOT NULL,
  sensor_status INTEGER NOT NULL,
  frames_dropped_on_board INTEGER NOT NULL
);
CREATE INDEX health_frames_by_session ON health_frames(session_id, host_time_ns);

CREATE TABLE link_counters (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  link_name TEXT NOT NULL,
  bytes_received INTEGER NOT NULL,
  frames_accepted INTEGER NOT NULL,
  star_lists INTEGER NOT NULL,
  star_windows INTEGER NOT NULL,
  health_frames INTEGER NOT NULL,
  crc_errors INTEGER NOT NULL,
  length_over_bound INTEGER NOT NULL,
  malformed INTEGER NOT NULL,
  unknown_type INTEGER NOT NULL,
  incomplete_dropped INTEGER NOT NULL,
  resyncs INTEGER NOT NULL,
  bytes_discarded INTEGER NOT NULL,
  reconnects INTEGER NOT NULL
);
CREATE INDEX link_counters_by_session ON link_counters(session_id, host_time_ns);

CREATE TABLE clock_estimates (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  offset_ns REAL NOT NULL,
  drift_ppm REAL NOT NULL,
  samples INTEGER NOT NULL,
  residual_std_ns REAL NOT NULL,
  valid INTEGER NOT NULL CHECK (valid IN (0, 1))
);
CREATE INDEX clock_estimates_by_session ON clock_estimates(session_id, host_time_ns);

CREATE TABLE events (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  position_id INTEGER REFERENCES positions(id),
  host_time_ns INTEGER NOT NULL,
  severity TEXT NOT NULL CHECK (severity IN ('info', 'warning', 'error')),
  kind TEXT NOT NULL,
  device TEXT NOT NULL,
  message TEXT NOT NULL,
  action TEXT NOT NULL CHECK (action IN ('none', 'retried', 'repeated', 'paused', 'ignored', 'aborted'))
);
CREATE INDEX events_by_session ON events(session_id, host_time_ns);

CREATE TABLE analysis_results (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  sequence_id INTEGER REFERENCES sequences(id),
  kind TEXT NOT NULL,
  result_json TEXT NOT NULL CHECK (json_valid(result_json)),
  created_utc TEXT NOT NULL
);
CREATE INDEX analysis_results_by_session ON analysis_results(session_id);
)sql";

// v2: the status `interrupted` (a CHECK constraint: SQLite changes one only by rebuilding the
// table, the documented create-copy-drop-rename procedure, run with foreign keys off; sessions
// has no index, trigger or view to recreate) and the one-writer lease of each session.
constexpr const char* kSchemaV2 = R"sql(
CREATE TABLE sessions_v2 (
  id INTEGER PRIMARY KEY,
  campaign_file_name TEXT NOT NULL,
  campaign_text TEXT NOT NULL,
  campaign_sha256 TEXT NOT NULL,
  bench_file_name TEXT NOT NULL,
  bench_text TEXT NOT NULL,
  bench_sha256 TEXT NOT NULL,
  software_version TEXT NOT NULL,
  turntable_idn TEXT NOT NULL,
  star_simulator_idn TEXT NOT NULL,
  sensor_model TEXT NOT NULL,
  sensor_serial TEXT NOT NULL,
  sensor_frame_rate_hz REAL NOT NULL,
  sensor_exposure_us INTEGER NOT NULL,
  operator_name TEXT NOT NULL,
  notes TEXT NOT NULL,
  started_utc TEXT NOT NULL,
  ended_utc TEXT,
  status TEXT NOT NULL
    CHECK (status IN ('running', 'completed', 'aborted', 'failed', 'paused', 'interrupted')),
  status_reason TEXT NOT NULL DEFAULT ''
);
INSERT INTO sessions_v2 (id, campaign_file_name, campaign_text, campaign_sha256, bench_file_name,
  bench_text, bench_sha256, software_version, turntable_idn, star_simulator_idn, sensor_model,
  sensor_serial, sensor_frame_rate_hz, sensor_exposure_us, operator_name, notes, started_utc,
  ended_utc, status, status_reason)
SELECT id, campaign_file_name, campaign_text, campaign_sha256, bench_file_name,
  bench_text, bench_sha256, software_version, turntable_idn, star_simulator_idn, sensor_model,
  sensor_serial, sensor_frame_rate_hz, sensor_exposure_us, operator_name, notes, started_utc,
  ended_utc, status, status_reason FROM sessions;
DROP TABLE sessions;
ALTER TABLE sessions_v2 RENAME TO sessions;

CREATE TABLE session_leases (
  session_id INTEGER PRIMARY KEY REFERENCES sessions(id),
  pid INTEGER NOT NULL,
  host TEXT NOT NULL,
  process_start TEXT NOT NULL,
  started_utc TEXT NOT NULL
);
)sql";

// v3: the per-session analysis (analysis/session_analysis.h) stored as runs: one row per run with
// its options, the program version and the whole result as JSON (result_schema: the version of
// that JSON's layout), and per position of every analysed scan and grid the figures a report needs.
// analysis_results (v1) stays: older files have rows in it and its API still writes it.
constexpr const char* kSchemaV3 = R"sql(
CREATE TABLE analysis_runs (
  id INTEGER PRIMARY KEY,
  session_id INTEGER NOT NULL REFERENCES sessions(id),
  created_utc TEXT NOT NULL,
  software_version TEXT NOT NULL,
  options_json TEXT NOT NULL CHECK (json_valid(options_json)),
  result_json TEXT NOT NULL CHECK (json_valid(result_json)),
  result_schema INTEGER NOT NULL CHECK (result_schema >= 1),
  model_source TEXT NOT NULL DEFAULT ''
);
CREATE INDEX analysis_runs_by_session ON analysis_runs(session_id);

CREATE TABLE analysis_scurve_points (
  run_id INTEGER NOT NULL REFERENCES analysis_runs(id),
  sequence_id INTEGER NOT NULL REFERENCES sequences(id),
  position_ordinal INTEGER NOT NULL,
  commanded_deg REAL NOT NULL,
  true_px REAL NOT NULL,
  true_subpixel REAL NOT NULL CHECK (true_subpixel >= 0 AND true_subpixel < 1),
  measured_px REAL NOT NULL,
  error_px REAL NOT NULL,
  fitted_px REAL NOT NULL,
  compensated_error_px REAL NOT NULL,
  compensated_given_model_error_px REAL,
  PRIMARY KEY (run_id, sequence_id, position_ordinal)
) WITHOUT ROWID;

CREATE TABLE analysis_grid_points (
  run_id INTEGER NOT NULL REFERENCES analysis_runs(id),
  sequence_id INTEGER NOT NULL REFERENCES sequences(id),
  position_ordinal INTEGER NOT NULL,
  outer_deg REAL NOT NULL,
  inner_deg REAL NOT NULL,
  residual_x_px REAL NOT NULL,
  residual_y_px REAL NOT NULL,
  accuracy_x_arcsec REAL NOT NULL,
  accuracy_y_arcsec REAL NOT NULL,
  residual_after_x_px REAL,
  residual_after_y_px REAL,
  accuracy_after_x_arcsec REAL,
  accuracy_after_y_arcsec REAL,
  PRIMARY KEY (run_id, sequence_id, position_ordinal)
) WITHOUT ROWID;
)sql";

// v4: a session's identity across stores (the archive, docs/archive.md): a UUID, generated when
// the session is created and here, in place, for every session already in the file (version 4,
// random: 122 bits from SQLite's randomblob(), a CSPRNG seeded by the OS), and the bench's name and
// the host that ran it. An upgraded session's bench name and host are unknown (''): the name is in
// the stored bench text, which SQL cannot parse, and the host was never recorded.
constexpr const char* kSchemaV4 = R"sql(
ALTER TABLE sessions ADD COLUMN uuid TEXT NOT NULL DEFAULT '';
ALTER TABLE sessions ADD COLUMN bench_name TEXT NOT NULL DEFAULT '';
ALTER TABLE sessions ADD COLUMN host TEXT NOT NULL DEFAULT '';
UPDATE sessions SET uuid = (SELECT lower(substr(h, 1, 8) || '-' || substr(h, 9, 4) || '-4' || substr(h, 14, 3) ||
  '-' || substr('89ab', 1 + (unicode(substr(h, 17, 1)) % 4), 1) || substr(h, 18, 3) || '-' ||
  substr(h, 21, 12)) FROM (SELECT hex(randomblob(16)) || sessions.id AS h));
CREATE UNIQUE INDEX sessions_by_uuid ON sessions(uuid);
)sql";

// v5: the adaptive settle decision of each position (docs/store.md, position_settling). A table of
// its own: positions measured with fixed settling have no row, and the positions table keeps its
// shape. Replaced with its position when a failed position is measured again on resume.
constexpr const char* kSchemaV5 = R"sql(
CREATE TABLE position_settling (
  position_id INTEGER PRIMARY KEY REFERENCES positions(id),
  outcome TEXT NOT NULL CHECK (outcome IN ('settled', 'capped', 'no_noise_estimate')),
  frames_looked_at INTEGER NOT NULL CHECK (frames_looked_at >= 0),
  waited_ns INTEGER NOT NULL CHECK (waited_ns >= 0),
  statistic REAL,
  noise_px REAL
);
)sql";

// Ordered; migration i takes a file from version i to i + 1. Append, never edit a released one.
constexpr std::array<Migration, 5> kMigrations = {
    {{1, kSchemaV1}, {2, kSchemaV2}, {3, kSchemaV3}, {4, kSchemaV4}, {5, kSchemaV5}}};
static_assert(kMigrations.back().toVersion == kSchemaVersion);

Result<std::int64_t> queryInt(sqlite::Connection& connection, const char* sql) {
  auto statement = connection.prepare(sql);
  if (!statement) return tl::unexpected(statement.error());
  auto row = statement->step();
  if (!row) return tl::unexpected(row.error());
  if (!*row) return fail(Errc::Storage, fmt::format("{}: no result from {}", connection.path(), sql));
  return statement->columnInt(0);
}

struct Probe {
  std::int64_t version = 0;
  std::int64_t objects = 0;  // rows of sqlite_schema
};

// Version and schema size from one snapshot: read apart, another process's migration could land
// between them and make a fresh store look like a foreign database.
Result<Probe> probe(sqlite::Connection& connection) {
  Probe p;
  auto version = queryInt(connection, "PRAGMA user_version");
  if (!version) return tl::unexpected(version.error());
  p.version = *version;
  auto objects = queryInt(connection, "SELECT count(*) FROM sqlite_schema");
  if (!objects) return tl::unexpected(objects.error());
  p.objects = *objects;
  return p;
}

Error foreignDatabase(const std::string& name) {
  return Error{
      Errc::Storage,
      fmt::format("{}: an SQLite database with other tables, not a starbench store: left untouched", name)};
}

// Runs with foreign keys off (a table rebuild drops a parent table); each migration checks the
// keys itself before it commits.
Status migrate(sqlite::Connection& connection, const std::string& name) {
  struct Locked {
    sqlite::Transaction transaction;
    std::int64_t version;
    std::int64_t objects;
  };
  const auto beginLocked = [&]() -> Result<Locked> {
    auto transaction = sqlite::Transaction::begin(connection, sqlite::Transaction::Kind::Immediate);
    if (!transaction) return tl::unexpected(transaction.error());
    auto current = probe(connection);
    if (!current) return tl::unexpected(current.error());
    return Locked{std::move(*transaction), current->version, current->objects};
  };
  return runMigrations(kMigrations, beginLocked, [&](const Migration& migration, Locked& locked) -> Status {
    if (locked.version == 0 && locked.objects > 0) return tl::unexpected(foreignDatabase(name));
    if (auto status = connection.exec(migration.sql); !status) {
      return fail(Errc::Storage, fmt::format("migration to schema version {} failed: {}", migration.toVersion,
                                             status.error().message));
    }
    auto violations = queryInt(connection, "SELECT count(*) FROM pragma_foreign_key_check");
    if (!violations) return tl::unexpected(violations.error());
    if (*violations != 0) {
      return fail(Errc::Storage,
                  fmt::format("{}: migration to schema version {} would break {} foreign key(s); "
                              "rolled back, the file is unchanged",
                              name, migration.toVersion, *violations));
    }
    // PRAGMA takes no bound parameters; the value is a compile-time constant, not data.
    const std::string pragma = fmt::format("PRAGMA user_version = {}", migration.toVersion);
    return connection.exec(pragma.c_str());
  });
}

// What SQLite says when it cannot create or open the -shm / -wal files of a WAL store.
bool isReadOnlyFailure(int primaryCode) {
  return primaryCode == SQLITE_READONLY || primaryCode == SQLITE_CANTOPEN || primaryCode == SQLITE_PERM;
}

// "file:" URI of a path: everything but unreserved characters and '/' percent-encoded.
std::string fileUri(const std::filesystem::path& path, std::string_view query) {
  const std::string absolute = std::filesystem::absolute(path).string();
  std::string uri = "file:";
  for (const char c : absolute) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) != 0 || c == '/' || c == '-' || c == '_' || c == '.' || c == '~') {
      uri += c;
    } else {
      uri += fmt::format("%{:02X}", u);
    }
  }
  uri += '?';
  uri += query;
  return uri;
}

std::uintmax_t fileSize(const std::filesystem::path& path) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  return ec ? 0 : size;
}

// A reader where SQLite cannot create the -shm / -wal files (an archived store in a read-only
// directory): the file is opened immutable, i.e. without locks and without the WAL. Refused when
// a -wal file holds commits the main file does not have yet, since they would silently be missing.
Result<sqlite::Connection> openImmutable(const std::filesystem::path& path) {
  const std::string name = path.string();
  const std::filesystem::path wal = name + "-wal";
  if (fileSize(wal) > 0) {
    return fail(
        Errc::Permission,
        fmt::format("{}: cannot read: {} holds commits not yet in the store, and SQLite cannot open it "
                    "here (read-only directory); copy the store with its -wal and -shm files to a writable "
                    "directory, or open it once where it can be written",
                    name, wal.string()));
  }
  return sqlite::Connection::open(fileUri(path, "immutable=1"), SQLITE_OPEN_READONLY | SQLITE_OPEN_URI,
                                  kBusyTimeoutMs, name);
}

// Why a writer cannot use an existing store, or empty when it can (as far as access(2) knows).
std::optional<Error> cannotWrite(const std::filesystem::path& path) {
  const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : ".";
  if (::access(parent.c_str(), W_OK) != 0) {
    return Error{
        Errc::Permission,
        fmt::format("cannot write {}: directory {} is read-only (SQLite needs to create the -wal and "
                    "-shm files beside the store); the reading commands still work",
                    path.string(), parent.string())};
  }
  if (::access(path.c_str(), W_OK) != 0) {
    return Error{Errc::Permission,
                 fmt::format("cannot write {}: the file is read-only; the reading commands still work",
                             path.string())};
  }
  return std::nullopt;
}

}  // namespace

Result<sqlite::Connection> openConnection(const std::filesystem::path& path, OpenMode mode, Access access,
                                          int extraFlags) {
  const std::string name = path.string();
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec);
  if (!exists) {
    if (access == Access::ReadOnly || mode == OpenMode::OpenExisting) {
      return fail(Errc::NotFound, fmt::format("{}: no such store file", name));
    }
    const std::filesystem::path parent = path.has_parent_path() ? path.parent_path() : ".";
    if (!std::filesystem::is_directory(parent, ec)) {
      return fail(Errc::NotFound, fmt::format("{}: cannot create the store: directory {} does not exist",
                                              name, parent.string()));
    }
    if (::access(parent.c_str(), W_OK) != 0) {
      return fail(Errc::Permission, fmt::format("{}: cannot create the store: directory {} is not writable",
                                                name, parent.string()));
    }
  } else if (std::filesystem::is_directory(path, ec)) {
    return fail(Errc::InvalidArgument, fmt::format("{}: is a directory, not a store file", name));
  } else if (access == Access::ReadWrite) {
    if (auto refused = cannotWrite(path)) return tl::unexpected(*refused);
  }

  int flags = access == Access::ReadOnly ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
  if (access == Access::ReadWrite && mode == OpenMode::CreateOrOpen) flags |= SQLITE_OPEN_CREATE;
  flags |= extraFlags;
  auto connection = sqlite::Connection::open(name, flags, kBusyTimeoutMs);
  if (!connection) {
    Error error = connection.error();
    if (!exists) {
      error.code = Errc::Permission;
      error.message =
          fmt::format("{}: cannot create the store (is the location writable?): {}", name, error.message);
    }
    return tl::unexpected(error);
  }

  // The first read of the file is what tells an SQLite file from anything else; nothing has been
  // written yet, so a refused file is left exactly as it was.
  int probeCode = SQLITE_OK;  // read before the transaction's rollback replaces it
  auto probed = [&]() -> Result<Probe> {
    auto transaction = sqlite::Transaction::begin(*connection, sqlite::Transaction::Kind::Deferred);
    if (!transaction) return tl::unexpected(transaction.error());
    auto p = probe(*connection);
    probeCode = sqlite3_errcode(connection->get()) & 0xff;
    if (!p) return p;
    if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
    return p;
  }();
  if (!probed && access == Access::ReadOnly && isReadOnlyFailure(probeCode)) {
    auto immutable = openImmutable(path);
    if (!immutable) return tl::unexpected(immutable.error());
    connection = std::move(immutable);
    probed = probe(*connection);
    probeCode = sqlite3_errcode(connection->get()) & 0xff;
  }
  if (!probed) {
    if (probeCode == SQLITE_NOTADB) {
      return fail(Errc::Storage, fmt::format("{}: not an SQLite database (not a starbench store)", name));
    }
    return tl::unexpected(probed.error());
  }
  if (probed->version > kSchemaVersion) {
    return fail(Errc::Storage,
                fmt::format("{}: schema version {} is newer than this program's ({}); use a newer starbench",
                            name, probed->version, kSchemaVersion));
  }
  if (probed->version == 0 && probed->objects > 0) return tl::unexpected(foreignDatabase(name));
  if (access == Access::ReadOnly && probed->version < 1) {
    return fail(Errc::Storage, fmt::format("{}: an empty file, not yet a starbench store", name));
  }

  if (access == Access::ReadWrite) {
    // WAL is a property of the file (it persists); synchronous is per connection. NORMAL in WAL:
    // a commit survives a killed process; on power loss the last commits before the next
    // checkpoint may be rolled back, never corrupted.
    // The switch needs the file to itself, and SQLite returns BUSY at once, without its busy
    // handler, while another process opening the same new store holds a lock: wait for it here,
    // as long as the busy timeout.
    {
      auto journal = connection->prepare("PRAGMA journal_mode = WAL");
      if (!journal) return tl::unexpected(journal.error());
      auto row = journal->step();
      auto waited = std::chrono::milliseconds(0);
      for (auto pause = std::chrono::milliseconds(1);
           !row && journal->lastStepWasBusy() && waited < std::chrono::milliseconds(kBusyTimeoutMs);
           pause = std::min(pause * 2, std::chrono::milliseconds(50))) {
        std::this_thread::sleep_for(pause);
        waited += pause;
        row = journal->step();
      }
      if (!row) return tl::unexpected(row.error());
      if (!*row || journal->columnText(0) != "wal") {
        return fail(Errc::Storage, fmt::format("{}: cannot switch to WAL journal mode", name));
      }
    }
    if (auto status = connection->exec("PRAGMA synchronous = NORMAL"); !status) {
      return tl::unexpected(status.error());
    }
    if (probed->version < kSchemaVersion) {
      if (auto status = connection->exec("PRAGMA foreign_keys = OFF"); !status)
        return tl::unexpected(status.error());
      if (auto status = migrate(*connection, name); !status) return tl::unexpected(status.error());
    }
  }
  if (auto status = connection->exec("PRAGMA foreign_keys = ON"); !status)
    return tl::unexpected(status.error());
  return connection;
}

Result<int> schemaVersion(sqlite::Connection& connection) {
  auto version = queryInt(connection, "PRAGMA user_version");
  if (!version) return tl::unexpected(version.error());
  return static_cast<int>(*version);
}

}  // namespace sb::db::schema
