#include "db/csv_export.h"

#include <fmt/format.h>

#include <charconv>
#include <system_error>

#include "csv_write.h"
#include "db/link_counter_columns.h"
#include "sqlite.h"

namespace sb::db {
namespace {

struct TableExport {
  const char* file;
  const char* sql;       // ?1 is the session id
  int sinceVersion = 1;  // the schema that added the table: an older archive has no such file
  // The sql's "{}" is where the link counters' columns go (kLinkCounterColumns, their one list).
  bool withLinkCounters = false;
};

// Column lists are spelled out (the link counters' come from their one list, in the table's order) so
// a CSV file's columns are the documented ones, in order.
constexpr TableExport kTables[] = {
    {"sessions.csv",
     "SELECT id, campaign_file_name, campaign_text, campaign_sha256, bench_file_name, bench_text, "
     "bench_sha256, "
     "software_version, turntable_idn, star_simulator_idn, sensor_model, sensor_serial, "
     "sensor_frame_rate_hz, "
     "sensor_exposure_us, operator_name, notes, started_utc, ended_utc, status, status_reason "
     "FROM sessions WHERE id = ?1"},
    {"sequences.csv",
     "SELECT id, session_id, ordinal, procedure_name, scanned_axis, parameters_json FROM sequences "
     "WHERE session_id = ?1 ORDER BY ordinal"},
    {"positions.csv",
     "SELECT p.id, p.sequence_id, p.ordinal, p.commanded_outer_deg, p.commanded_inner_deg, "
     "p.readback_outer_deg, "
     "p.readback_inner_deg, p.star_magnitude, p.star_band_lo_nm, p.star_band_hi_nm, p.star_status_bits, "
     "p.settle_time_ns, p.started_host_ns, p.finished_host_ns, p.status, p.attempts "
     "FROM positions p JOIN sequences q ON p.sequence_id = q.id WHERE q.session_id = ?1 "
     "ORDER BY q.ordinal, p.ordinal"},
    {"samples.csv",
     "SELECT s.position_id, s.sample_index, s.frame_counter, s.sensor_time_us, s.host_time_ns, "
     "s.exposure_us, "
     "s.sensor_status, s.star_count, s.x_px, s.y_px, s.grey_sum, s.peak, s.pixel_count, s.flags "
     "FROM samples s JOIN positions p ON s.position_id = p.id JOIN sequences q ON p.sequence_id = q.id "
     "WHERE q.session_id = ?1 ORDER BY q.ordinal, p.ordinal, s.sample_index"},
    {"raw_windows.csv",
     "SELECT w.id, w.position_id, w.frame_counter, w.star_index, w.col0, w.row0, w.width_px, w.height_px, "
     "w.pixels_u16le FROM raw_windows w JOIN positions p ON w.position_id = p.id JOIN sequences q "
     "ON p.sequence_id = q.id WHERE q.session_id = ?1 ORDER BY w.id"},
    {"health_frames.csv",
     "SELECT id, session_id, position_id, host_time_ns, sensor_time_us, temperature_centi_c, sensor_status, "
     "frames_dropped_on_board FROM health_frames WHERE session_id = ?1 ORDER BY host_time_ns, id"},
    {"link_counters.csv",
     "SELECT id, session_id, position_id, host_time_ns, link_name, {} FROM link_counters "
     "WHERE session_id = ?1 ORDER BY host_time_ns, id",
     1, true},
    {"clock_estimates.csv",
     "SELECT id, session_id, position_id, host_time_ns, offset_ns, drift_ppm, samples, residual_std_ns, "
     "valid "
     "FROM clock_estimates WHERE session_id = ?1 ORDER BY host_time_ns, id"},
    {"events.csv",
     "SELECT id, session_id, position_id, host_time_ns, severity, kind, device, message, action FROM events "
     "WHERE session_id = ?1 ORDER BY host_time_ns, id"},
    {"analysis_results.csv",
     "SELECT id, session_id, sequence_id, kind, result_json, created_utc FROM analysis_results "
     "WHERE session_id = ?1 ORDER BY id"},
    {"analysis_runs.csv",
     "SELECT id, session_id, created_utc, software_version, options_json, result_json, result_schema, "
     "model_source FROM analysis_runs WHERE session_id = ?1 ORDER BY id",
     3},
    {"analysis_scurve_points.csv",
     "SELECT p.run_id, p.sequence_id, p.position_ordinal, p.commanded_deg, p.true_px, p.true_subpixel, "
     "p.measured_px, p.error_px, p.fitted_px, p.compensated_error_px, p.compensated_given_model_error_px "
     "FROM analysis_scurve_points p JOIN analysis_runs r ON p.run_id = r.id WHERE r.session_id = ?1 "
     "ORDER BY p.run_id, p.sequence_id, p.position_ordinal",
     3},
    {"analysis_grid_points.csv",
     "SELECT p.run_id, p.sequence_id, p.position_ordinal, p.outer_deg, p.inner_deg, p.residual_x_px, "
     "p.residual_y_px, p.accuracy_x_arcsec, p.accuracy_y_arcsec, p.residual_after_x_px, "
     "p.residual_after_y_px, p.accuracy_after_x_arcsec, p.accuracy_after_y_arcsec "
     "FROM analysis_grid_points p JOIN analysis_runs r ON p.run_id = r.id WHERE r.session_id = ?1 "
     "ORDER BY p.run_id, p.sequence_id, p.position_ordinal",
     3},
};

void appendValue(std::string& line, const sqlite::Statement& row, int column) {
  switch (row.columnType(column)) {
    case SQLITE_NULL:
      return;
    case SQLITE_INTEGER:
      line += std::to_string(row.columnInt(column));
      return;
    case SQLITE_FLOAT:
      csv::appendReal(line, row.columnDouble(column));
      return;
    case SQLITE_BLOB:
      // Only raw_windows has a blob.
      csv::appendPixels(line, row.columnBlob(column));
      return;
    default:
      csv::appendField(line, row.columnText(column));
  }
}

}  // namespace

Result<std::vector<std::filesystem::path>> exportCsv(const Store& store, SessionId session,
                                                     const std::filesystem::path& directory,
                                                     const CsvExportOptions& options) {
  if (auto found = store.session(session); !found) return tl::unexpected(found.error());
  if (auto ready = csv::prepareDirectory(directory, options); !ready) return tl::unexpected(ready.error());
  sqlite::Connection& connection = store.connection();
  // One snapshot for every file, even while a writer is committing.
  auto transaction = sqlite::Transaction::begin(connection, sqlite::Transaction::Kind::Deferred);
  if (!transaction) return tl::unexpected(transaction.error());
  std::vector<std::filesystem::path> written;
  for (const TableExport& table : kTables) {
    if (store.schemaVersion() < table.sinceVersion) continue;
    const std::string sql = table.withLinkCounters
                                ? fmt::format(fmt::runtime(table.sql), linkCounterColumnList())
                                : std::string(table.sql);
    auto statement = connection.prepare(sql);
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, session);
    const std::filesystem::path file = directory / table.file;
    auto out = csv::TableFile::open(file, options);
    if (!out) return tl::unexpected(out.error());
    std::string line;
    for (int c = 0; c < statement->columnCount(); ++c) {
      if (c > 0) line += ',';
      csv::appendField(line, statement->columnName(c));
    }
    if (auto ok = out->addLine(line); !ok) return tl::unexpected(ok.error());
    for (;;) {
      auto row = statement->step();
      if (!row) return tl::unexpected(row.error());
      if (!*row) break;
      line.clear();
      for (int c = 0; c < statement->columnCount(); ++c) {
        if (c > 0) line += ',';
        appendValue(line, *statement, c);
      }
      if (auto ok = out->addLine(line); !ok) return tl::unexpected(ok.error());
    }
    if (auto ok = out->close(); !ok) return tl::unexpected(ok.error());
    written.push_back(file);
  }
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return written;
}

}  // namespace sb::db

namespace sb::db {

Result<std::vector<std::filesystem::path>> Store::writeCsv(SessionId session,
                                                           const std::filesystem::path& directory,
                                                           const CsvExportOptions& options) const {
  return exportCsv(*this, session, directory, options);
}

}  // namespace sb::db

namespace sb::db::csv {

Status prepareDirectory(const std::filesystem::path& directory, const CsvExportOptions& options) {
  std::error_code ec;
  std::filesystem::create_directories(directory, ec);
  if (ec || !std::filesystem::is_directory(directory)) {
    return fail(Errc::Io, fmt::format("CSV export: cannot create directory {}: {}", directory.string(),
                                      ec ? ec.message() : "not a directory"));
  }
  if (options.overwrite) return {};
  const bool empty = std::filesystem::is_empty(directory, ec);
  if (ec) {
    return fail(Errc::Io,
                fmt::format("CSV export: cannot list directory {}: {}", directory.string(), ec.message()));
  }
  if (!empty) {
    return fail(Errc::InvalidArgument,
                fmt::format("CSV export: directory {} is not empty: choose an empty or new directory, or "
                            "use --force to replace the CSV files in it",
                            directory.string()));
  }
  return {};
}

void appendField(std::string& line, std::string_view text) {
  if (text.find_first_of(",\"\r\n") == std::string_view::npos) {
    line += text;
    return;
  }
  line += '"';
  for (const char c : text) {
    if (c == '"') line += '"';
    line += c;
  }
  line += '"';
}

void appendReal(std::string& line, double value) {
  char buffer[32];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  line.append(buffer, result.ptr);
}

void appendPixels(std::string& line, std::span<const std::uint8_t> bytes) {
  for (std::size_t i = 0; i + 1 < bytes.size(); i += 2) {
    if (i > 0) line += ' ';
    line += std::to_string(bytes[i] | (bytes[i + 1] << 8));
  }
}

Result<TableFile> TableFile::open(const std::filesystem::path& file, const CsvExportOptions& options) {
  auto out = WriteFile::open(file, options.overwrite ? WriteMode::Replace : WriteMode::CreateNew);
  if (!out) return fail(out.error().code, "CSV export: " + out.error().message);
  return TableFile(std::move(*out));
}

Status TableFile::addLine(std::string_view line) {
  pending_ += line;
  pending_ += "\r\n";
  return flush(false);
}

Status TableFile::flush(bool always) {
  // Few system calls, bounded memory.
  constexpr std::size_t kChunkBytes = 1 << 16;
  if (pending_.empty() || (!always && pending_.size() < kChunkBytes)) return {};
  auto status = out_.write(pending_);
  pending_.clear();
  if (!status) return fail(Errc::Io, "CSV export: " + status.error().message);
  return {};
}

Status TableFile::close() {
  if (auto ok = flush(true); !ok) return ok;
  if (auto ok = out_.close(); !ok) return fail(Errc::Io, "CSV export: " + ok.error().message);
  return {};
}

}  // namespace sb::db::csv
