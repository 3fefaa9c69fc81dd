#include "archive_schema.h"

#include <fmt/format.h>

#include <array>

#include "db/archive.h"
#include "migration_runner.h"

namespace sb::db::archive::schema {
namespace {

// The archive's key, arbitrary but fixed: init runs under it so that two at once take turns.
constexpr const char* kInitLock = "SELECT pg_advisory_xact_lock(7355608190214)";

// v1: the store's logical schema (docs/store.md) in schema `starbench`, every row keyed by its
// session's UUID and, below the session, by the keys that mean the same in every file: a
// sequence's ordinal, a position's (sequence ordinal, ordinal), a sample's index. Rows a file
// numbers (events, windows, health frames, ...) keep that number as source_id. id columns are the
// archive's own numbers, for the reading commands. REAL is float8 (the same 64 bits). Columns:
// docs/archive.md.
constexpr const char* kArchiveV1 = R"sql(
CREATE SCHEMA IF NOT EXISTS starbench;
CREATE TABLE starbench.schema_version (version integer NOT NULL);
INSERT INTO starbench.schema_version VALUES (0);

CREATE TABLE starbench.sessions (
  id bigserial UNIQUE,
  uuid uuid PRIMARY KEY,
  source_session_id bigint NOT NULL,
  bench_name text NOT NULL,
  host text NOT NULL,
  campaign_file_name text NOT NULL,
  campaign_text text NOT NULL,
  campaign_sha256 text NOT NULL,
  bench_file_name text NOT NULL,
  bench_text text NOT NULL,
  bench_sha256 text NOT NULL,
  software_version text NOT NULL,
  turntable_idn text NOT NULL,
  star_simulator_idn text NOT NULL,
  sensor_model text NOT NULL,
  sensor_serial text NOT NULL,
  sensor_frame_rate_hz float8 NOT NULL,
  sensor_exposure_us bigint NOT NULL,
  operator_name text NOT NULL,
  notes text NOT NULL,
  started_utc text NOT NULL,
  ended_utc text,
  status text NOT NULL
    CHECK (status IN ('running', 'completed', 'aborted', 'failed', 'paused', 'interrupted')),
  status_reason text NOT NULL,
  pushed_from text NOT NULL,
  pushed_utc timestamptz NOT NULL DEFAULT now()
);
CREATE INDEX sessions_by_sensor ON starbench.sessions (sensor_serial, started_utc);
CREATE INDEX sessions_by_bench ON starbench.sessions (bench_name, started_utc);

CREATE TABLE starbench.sequences (
  id bigserial UNIQUE,
  session_uuid uuid NOT NULL REFERENCES starbench.sessions (uuid),
  ordinal bigint NOT NULL,
  procedure_name text NOT NULL,
  scanned_axis text NOT NULL CHECK (scanned_axis IN ('outer', 'inner', 'both', 'none')),
  parameters_json text NOT NULL,
  PRIMARY KEY (session_uuid, ordinal)
);

CREATE TABLE starbench.positions (
  id bigserial UNIQUE,
  session_uuid uuid NOT NULL,
  sequence_ordinal bigint NOT NULL,
  ordinal bigint NOT NULL,
  commanded_outer_deg float8 NOT NULL,
  commanded_inner_deg float8 NOT NULL,
  readback_outer_deg float8,
  readback_inner_deg float8,
  star_magnitude float8,
  star_band_lo_nm bigint,
  star_band_hi_nm bigint,
  star_status_bits bigint,
  settle_time_ns bigint NOT NULL,
  started_host_ns bigint NOT NULL,
  finished_host_ns bigint NOT NULL,
  status text NOT NULL CHECK (status IN ('complete', 'failed')),
  attempts bigint NOT NULL CHECK (attempts >= 1),
  PRIMARY KEY (session_uuid, sequence_ordinal, ordinal),
  FOREIGN KEY (session_uuid, sequence_ordinal) REFERENCES starbench.sequences (session_uuid, ordinal)
);

-- No foreign key to positions: push writes a position and its samples in one transaction, and a
-- per-row key check would halve the COPY rate (docs/figures.md).
CREATE TABLE starbench.samples (
  session_uuid uuid NOT NULL,
  sequence_ordinal bigint NOT NULL,
  position_ordinal bigint NOT NULL,
  sample_index bigint NOT NULL,
  frame_counter bigint NOT NULL,
  sensor_time_us bigint NOT NULL,
  host_time_ns bigint NOT NULL,
  exposure_us bigint NOT NULL,
  sensor_status integer NOT NULL,
  star_count bigint NOT NULL,
  x_px float8 NOT NULL,
  y_px float8 NOT NULL,
  grey_sum bigint NOT NULL,
  peak integer NOT NULL,
  pixel_count integer NOT NULL,
  flags integer NOT NULL,
  PRIMARY KEY (session_uuid, sequence_ordinal, position_ordinal, sample_index)
);

CREATE TABLE starbench.raw_windows (
  session_uuid uuid NOT NULL,
  source_id bigint NOT NULL,
  sequence_ordinal bigint NOT NULL,
  position_ordinal bigint NOT NULL,
  frame_counter bigint NOT NULL,
  star_index integer NOT NULL,
  col0 integer NOT NULL,
  row0 integer NOT NULL,
  width_px integer NOT NULL,
  height_px integer NOT NULL,
  pixels_u16le bytea NOT NULL,
  PRIMARY KEY (session_uuid, source_id)
);
CREATE INDEX raw_windows_by_position ON starbench.raw_windows (session_uuid, sequence_ordinal, position_ordinal);

CREATE TABLE starbench.health_frames (
  session_uuid uuid NOT NULL REFERENCES starbench.sessions (uuid),
  source_id bigint NOT NULL,
  sequence_ordinal bigint,
  position_ordinal bigint,
  host_time_ns bigint NOT NULL,
  sensor_time_us bigint NOT NULL,
  temperature_centi_c integer NOT NULL,
  sensor_status integer NOT NULL,
  frames_dropped_on_board bigint NOT NULL,
  PRIMARY KEY (session_uuid, source_id)
);

CREATE TABLE starbench.link_counters (
  session_uuid uuid NOT NULL REFERENCES starbench.sessions (uuid),
  source_id bigint NOT NULL,
  sequence_ordinal bigint,
  position_ordinal bigint,
  host_time_ns bigint NOT NULL,
  link_name text NOT NULL,
  bytes_received bigint NOT NULL,
  frames_accepted bigint NOT NULL,
  star_lists bigint NOT NULL,
  star_windows bigint NOT NULL,
  health_frames bigint NOT NULL,
  crc_errors bigint NOT NULL,
  length_over_bound bigint NOT NULL,
  malformed bigint NOT NULL,
  unknown_type bigint NOT NULL,
  incomplete_dropped bigint NOT NULL,
  resyncs bigint NOT NULL,
  bytes_discarded bigint NOT NULL,
  reconnects bigint NOT NULL,
  PRIMARY KEY (session_uuid, source_id)
);

CREATE TABLE starbench.clock_estimates (
  session_uuid uuid NOT NULL REFERENCES starbench.sessions (uuid),
  source_id bigint NOT NULL,
  sequence_ordinal bigint,
  position_ordinal bigint,
  host_time_ns bigint NOT NULL,
  offset_ns float8 NOT NULL,
  drift_ppm float8 NOT NULL,
  samples bigint NOT NULL,
  residual_std_ns float8 NOT NULL,
  valid integer NOT NULL CHECK (valid IN (0, 1)),
  PRIMARY KEY (session_uuid, source_id)
);

CREATE TABLE starbench.events (
  session_uuid uuid NOT NULL REFERENCES starbench.sessions (uuid),
  source_id bigint NOT NULL,
  sequence_ordinal bigint,
  position_ordinal bigint,
  host_time_ns bigint NOT NULL,
  severity text NOT NULL,
  kind text NOT NULL,
  device text NOT NULL,
  message text NOT NULL,
  action text NOT NULL,
  PRIMARY KEY (session_uuid, source_id)
);

CREATE TABLE starbench.analysis_results (
  session_uuid uuid NOT NULL REFERENCES starbench.sessions (uuid),
  source_id bigint NOT NULL,
  sequence_ordinal bigint,
  kind text NOT NULL,
  result_json text NOT NULL,
  created_utc text NOT NULL,
  PRIMARY KEY (session_uuid, source_id)
);

CREATE TABLE starbench.analysis_runs (
  id bigserial UNIQUE,
  session_uuid uuid NOT NULL REFERENCES starbench.sessions (uuid),
  source_id bigint NOT NULL,
  created_utc text NOT NULL,
  software_version text NOT NULL,
  options_json text NOT NULL,
  result_json text NOT NULL,
  result_schema integer NOT NULL,
  model_source text NOT NULL,
  PRIMARY KEY (session_uuid, source_id)
);

CREATE TABLE starbench.analysis_scurve_points (
  session_uuid uuid NOT NULL,
  run_source_id bigint NOT NULL,
  sequence_ordinal bigint NOT NULL,
  position_ordinal bigint NOT NULL,
  commanded_deg float8 NOT NULL,
  true_px float8 NOT NULL,
  true_subpixel float8 NOT NULL,
  measured_px float8 NOT NULL,
  error_px float8 NOT NULL,
  fitted_px float8 NOT NULL,
  compensated_error_px float8 NOT NULL,
  compensated_given_model_error_px float8,
  PRIMARY KEY (session_uuid, run_source_id, sequence_ordinal, position_ordinal),
  FOREIGN KEY (session_uuid, run_source_id) REFERENCES starbench.analysis_runs (session_uuid, source_id)
);

CREATE TABLE starbench.analysis_grid_points (
  session_uuid uuid NOT NULL,
  run_source_id bigint NOT NULL,
  sequence_ordinal bigint NOT NULL,
  position_ordinal bigint NOT NULL,
  outer_deg float8 NOT NULL,
  inner_deg float8 NOT NULL,
  residual_x_px float8 NOT NULL,
  residual_y_px float8 NOT NULL,
  accuracy_x_arcsec float8 NOT NULL,
  accuracy_y_arcsec float8 NOT NULL,
  residual_after_x_px float8,
  residual_after_y_px float8,
  accuracy_after_x_arcsec float8,
  accuracy_after_y_arcsec float8,
  PRIMARY KEY (session_uuid, run_source_id, sequence_ordinal, position_ordinal),
  FOREIGN KEY (session_uuid, run_source_id) REFERENCES starbench.analysis_runs (session_uuid, source_id)
);
)sql";

// v2: the file's row ids of sequences and positions, which v1 left out, so that `export --db URL`
// writes the CSV files of the file's export byte for byte (their ids and the sequence_id /
// position_id columns that point at them). NULL in a session pushed before: its next push from
// the file fills them; until then the archive's export refuses it.
constexpr const char* kArchiveV2 = R"sql(
ALTER TABLE starbench.sequences ADD COLUMN source_id bigint;
ALTER TABLE starbench.positions ADD COLUMN source_id bigint;
)sql";

// Ordered; append, never edit a released one.
constexpr std::array<Migration, 2> kMigrations = {{{1, kArchiveV1}, {2, kArchiveV2}}};
static_assert(kMigrations.back().toVersion == kArchiveSchemaVersion);

}  // namespace

Result<int> version(pg::Connection& connection) {
  auto rows = connection.query("SELECT to_regclass('starbench.schema_version') IS NOT NULL");
  if (!rows) return tl::unexpected(rows.error());
  if (rows->text(0, 0) != "t") return 0;
  auto v = connection.query("SELECT max(version) FROM starbench.schema_version");
  if (!v) return tl::unexpected(v.error());
  const int found = v->isNull(0, 0) ? 0 : static_cast<int>(v->integer(0, 0));
  if (found > kArchiveSchemaVersion) {
    return fail(Errc::Storage,
                fmt::format("{}: the archive's schema version {} is newer than this program's ({}); use a "
                            "newer starbench",
                            connection.name(), found, kArchiveSchemaVersion));
  }
  return found;
}

Result<InitReport> migrate(pg::Connection& connection) {
  InitReport report;
  bool first = true;
  struct Locked {
    pg::Transaction transaction;
    int version;
  };
  const auto beginLocked = [&]() -> Result<Locked> {
    auto transaction = pg::Transaction::begin(connection);
    if (!transaction) return tl::unexpected(transaction.error());
    if (auto status = connection.exec(kInitLock); !status) return tl::unexpected(status.error());
    auto current = version(connection);
    if (!current) return tl::unexpected(current.error());
    if (first) report.fromVersion = *current;
    first = false;
    return Locked{std::move(*transaction), *current};
  };
  const auto migrated =
      runMigrations(kMigrations, beginLocked, [&](const Migration& migration, Locked&) -> Status {
        if (auto status = connection.exec(migration.sql); !status) {
          return fail(Errc::Storage, fmt::format("archive migration to version {} failed: {}",
                                                 migration.toVersion, status.error().message));
        }
        auto set = connection.query("UPDATE starbench.schema_version SET version = $1",
                                    {std::to_string(migration.toVersion)});
        if (!set) return tl::unexpected(set.error());
        return {};
      });
  if (!migrated) return tl::unexpected(migrated.error());
  auto now = version(connection);
  if (!now) return tl::unexpected(now.error());
  report.toVersion = *now;
  return report;
}

}  // namespace sb::db::archive::schema

namespace sb::db::archive {

Result<InitReport> init(const std::string& url) {
  auto connection = pg::Connection::connect(url);
  if (!connection) return tl::unexpected(connection.error());
  return schema::migrate(*connection);
}

}  // namespace sb::db::archive
