#include "archive_export.h"

#include <fmt/format.h>

#include <cstdint>
#include <string>

#include "csv_write.h"
#include "db/link_counter_columns.h"

namespace sb::db::archive {
namespace {

struct TableExport {
  const char* file;
  std::string sql;  // $1 is the session's UUID; the columns and order of csv_export.cpp's
};

// The file's numbers: a session's, its rows' source_id, a sequence's or position's row id (schema
// 2), found through the (sequence ordinal, position ordinal) a row is archived under.
constexpr const char* kSessionId = "(SELECT source_session_id FROM starbench.sessions WHERE uuid = $1)";

std::string positionIdJoin(const char* alias) {
  return fmt::format(
      "LEFT JOIN starbench.positions p ON p.session_uuid = {0}.session_uuid AND p.sequence_ordinal = "
      "{0}.sequence_ordinal AND p.ordinal = {0}.position_ordinal ",
      alias);
}

std::string sequenceIdJoin(const char* alias) {
  return fmt::format(
      "LEFT JOIN starbench.sequences q ON q.session_uuid = {0}.session_uuid AND q.ordinal = "
      "{0}.sequence_ordinal ",
      alias);
}

std::vector<TableExport> tables() {
  std::vector<std::string> sql;
  const auto add = [&sql](std::string text) { sql.push_back(std::move(text)); };
  add("SELECT source_session_id AS id, campaign_file_name, campaign_text, campaign_sha256, bench_file_name, "
      "bench_text, bench_sha256, software_version, turntable_idn, star_simulator_idn, sensor_model, "
      "sensor_serial, sensor_frame_rate_hz, sensor_exposure_us, operator_name, notes, started_utc, "
      "ended_utc, "
      "status, status_reason FROM starbench.sessions WHERE uuid = $1");
  add(
      fmt::format("SELECT source_id AS id, {} AS session_id, ordinal, procedure_name, scanned_axis, "
                  "parameters_json FROM starbench.sequences WHERE session_uuid = $1 ORDER BY ordinal",
                  kSessionId));
  add("SELECT p.source_id AS id, q.source_id AS sequence_id, p.ordinal, p.commanded_outer_deg, "
      "p.commanded_inner_deg, p.readback_outer_deg, p.readback_inner_deg, p.star_magnitude, "
      "p.star_band_lo_nm, "
      "p.star_band_hi_nm, p.star_status_bits, p.settle_time_ns, p.started_host_ns, p.finished_host_ns, "
      "p.status, p.attempts FROM starbench.positions p JOIN starbench.sequences q ON q.session_uuid = "
      "p.session_uuid AND q.ordinal = p.sequence_ordinal WHERE p.session_uuid = $1 ORDER BY "
      "p.sequence_ordinal, p.ordinal");
  add("SELECT p.source_id AS position_id, s.sample_index, s.frame_counter, s.sensor_time_us, s.host_time_ns, "
      "s.exposure_us, s.sensor_status, s.star_count, s.x_px, s.y_px, s.grey_sum, s.peak, s.pixel_count, "
      "s.flags FROM starbench.samples s " +
      positionIdJoin("s") +
      "WHERE s.session_uuid = $1 ORDER BY s.sequence_ordinal, s.position_ordinal, s.sample_index");
  add("SELECT w.source_id AS id, p.source_id AS position_id, w.frame_counter, w.star_index, w.col0, w.row0, "
      "w.width_px, w.height_px, w.pixels_u16le FROM starbench.raw_windows w " +
      positionIdJoin("w") + "WHERE w.session_uuid = $1 ORDER BY w.source_id");
  add(fmt::format(
      "SELECT t.source_id AS id, {} AS session_id, p.source_id AS position_id, t.host_time_ns, "
      "t.sensor_time_us, t.temperature_centi_c, t.sensor_status, t.frames_dropped_on_board FROM "
      "starbench.health_frames t {}WHERE t.session_uuid = $1 ORDER BY t.host_time_ns, t.source_id",
      kSessionId, positionIdJoin("t")));
  add(
      fmt::format("SELECT t.source_id AS id, {} AS session_id, p.source_id AS position_id, t.host_time_ns, "
                  "t.link_name, {} FROM starbench.link_counters t {}WHERE t.session_uuid = $1 ORDER BY "
                  "t.host_time_ns, t.source_id",
                  kSessionId, linkCounterColumnList("t."), positionIdJoin("t")));
  add(
      fmt::format("SELECT t.source_id AS id, {} AS session_id, p.source_id AS position_id, t.host_time_ns, "
                  "t.offset_ns, t.drift_ppm, t.samples, t.residual_std_ns, t.valid FROM "
                  "starbench.clock_estimates t {}WHERE t.session_uuid = $1 ORDER BY t.host_time_ns, "
                  "t.source_id",
                  kSessionId, positionIdJoin("t")));
  add(
      fmt::format("SELECT t.source_id AS id, {} AS session_id, p.source_id AS position_id, t.host_time_ns, "
                  "t.severity, t.kind, t.device, t.message, t.action FROM starbench.events t {}WHERE "
                  "t.session_uuid = $1 ORDER BY t.host_time_ns, t.source_id",
                  kSessionId, positionIdJoin("t")));
  add(fmt::format(
      "SELECT t.source_id AS id, {} AS session_id, q.source_id AS sequence_id, t.kind, "
      "t.result_json, t.created_utc FROM starbench.analysis_results t {}WHERE t.session_uuid = $1 "
      "ORDER BY t.source_id",
      kSessionId, sequenceIdJoin("t")));
  add(fmt::format(
      "SELECT source_id AS id, {} AS session_id, created_utc, software_version, options_json, "
      "result_json, result_schema, model_source FROM starbench.analysis_runs WHERE session_uuid = "
      "$1 ORDER BY source_id",
      kSessionId));
  add(
      fmt::format("SELECT t.run_source_id AS run_id, q.source_id AS sequence_id, t.position_ordinal, "
                  "t.commanded_deg, t.true_px, t.true_subpixel, t.measured_px, t.error_px, t.fitted_px, "
                  "t.compensated_error_px, t.compensated_given_model_error_px FROM "
                  "starbench.analysis_scurve_points t {}WHERE t.session_uuid = $1 ORDER BY t.run_source_id, "
                  "q.source_id, t.position_ordinal",
                  sequenceIdJoin("t")));
  add(fmt::format(
      "SELECT t.run_source_id AS run_id, q.source_id AS sequence_id, t.position_ordinal, "
      "t.outer_deg, t.inner_deg, t.residual_x_px, t.residual_y_px, t.accuracy_x_arcsec, "
      "t.accuracy_y_arcsec, t.residual_after_x_px, t.residual_after_y_px, t.accuracy_after_x_arcsec, "
      "t.accuracy_after_y_arcsec FROM starbench.analysis_grid_points t {}WHERE t.session_uuid = $1 "
      "ORDER BY t.run_source_id, q.source_id, t.position_ordinal",
      sequenceIdJoin("t")));
  const char* files[] = {"sessions.csv",
                         "sequences.csv",
                         "positions.csv",
                         "samples.csv",
                         "raw_windows.csv",
                         "health_frames.csv",
                         "link_counters.csv",
                         "clock_estimates.csv",
                         "events.csv",
                         "analysis_results.csv",
                         "analysis_runs.csv",
                         "analysis_scurve_points.csv",
                         "analysis_grid_points.csv"};
  std::vector<TableExport> out;
  for (std::size_t i = 0; i < sql.size(); ++i) out.push_back({files[i], std::move(sql[i])});
  return out;
}

// PostgreSQL's type numbers (pg_type.dat), stable since forever.
constexpr Oid kByteaOid = 17;
constexpr Oid kFloat8Oid = 701;

int hexDigit(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return c - 'A' + 10;
}

// bytea's hex output, \x0a0b...
std::vector<std::uint8_t> byteaBytes(const std::string& text) {
  std::vector<std::uint8_t> bytes;
  for (std::size_t i = 2; i + 1 < text.size(); i += 2)
    bytes.push_back(static_cast<std::uint8_t>(hexDigit(text[i]) * 16 + hexDigit(text[i + 1])));
  return bytes;
}

void appendValue(std::string& line, const pg::Rows& rows, int row, int column) {
  if (rows.isNull(row, column)) return;
  switch (rows.columnType(column)) {
    case kFloat8Oid:
      csv::appendReal(line, rows.real(row, column));
      return;
    case kByteaOid:
      csv::appendPixels(line, byteaBytes(rows.text(row, column)));
      return;
    default:
      // Integers come as their decimal text, as the file's export writes them.
      csv::appendField(line, rows.text(row, column));
  }
}

}  // namespace

Result<std::vector<std::filesystem::path>> exportCsv(pg::Connection& connection, SessionId session,
                                                     const std::filesystem::path& directory,
                                                     const CsvExportOptions& options) {
  // One snapshot for every file, even while a bench is pushing.
  auto transaction = pg::Transaction::begin(connection, "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY");
  if (!transaction) return tl::unexpected(transaction.error());
  if (auto s = connection.exec("SET LOCAL bytea_output = 'hex'"); !s) return tl::unexpected(s.error());
  auto found =
      connection.query("SELECT uuid FROM starbench.sessions WHERE id = $1", {std::to_string(session)});
  if (!found) return tl::unexpected(found.error());
  if (found->size() == 0)
    return fail(Errc::NotFound, fmt::format("no session {} in {}", session, connection.name()));
  const std::string uuid = found->text(0, 0);
  auto missing = connection.query(
      "SELECT (SELECT count(*) FROM starbench.sequences WHERE session_uuid = $1 AND source_id IS NULL) + "
      "(SELECT count(*) FROM starbench.positions WHERE session_uuid = $1 AND source_id IS NULL)",
      {uuid});
  if (!missing) return tl::unexpected(missing.error());
  if (missing->integer(0, 0) > 0) {
    return fail(
        Errc::NotFound,
        fmt::format("session {} of {} (UUID {}) was archived before the archive's schema 2: its file's "
                    "sequence and position ids, which the CSV files carry, are not there yet; push it "
                    "again from its file (starbench archive push --db FILE --to URL), which fills them",
                    session, connection.name(), uuid));
  }
  if (auto ready = csv::prepareDirectory(directory, options); !ready) return tl::unexpected(ready.error());
  std::vector<std::filesystem::path> written;
  for (const TableExport& table : tables()) {
    auto rows = connection.query(table.sql, {uuid});
    if (!rows) return tl::unexpected(rows.error());
    const std::filesystem::path file = directory / table.file;
    auto out = csv::TableFile::open(file, options);
    if (!out) return tl::unexpected(out.error());
    std::string line;
    for (int c = 0; c < rows->columnCount(); ++c) {
      if (c > 0) line += ',';
      csv::appendField(line, rows->columnName(c));
    }
    if (auto ok = out->addLine(line); !ok) return tl::unexpected(ok.error());
    for (int r = 0; r < rows->size(); ++r) {
      line.clear();
      for (int c = 0; c < rows->columnCount(); ++c) {
        if (c > 0) line += ',';
        appendValue(line, *rows, r, c);
      }
      if (auto ok = out->addLine(line); !ok) return tl::unexpected(ok.error());
    }
    if (auto ok = out->close(); !ok) return tl::unexpected(ok.error());
    written.push_back(file);
  }
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return written;
}

}  // namespace sb::db::archive
