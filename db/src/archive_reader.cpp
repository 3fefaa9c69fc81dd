// The archive as a SessionReader: the reading commands and the replay on PostgreSQL. Statistics
// are summarize() over the samples in index order, as the file's reader computes them, from
// float8 values that came back with their bits: the same numbers to the last digit.

#include <fmt/format.h>

#include <map>

#include "archive_export.h"
#include "archive_pg.h"
#include "archive_schema.h"
#include "db/archive.h"
#include "db/store.h"

namespace sb::db::archive {
namespace {

constexpr const char* kSessionColumns =
    "id, uuid, bench_name, host, campaign_file_name, campaign_text, campaign_sha256, bench_file_name, "
    "bench_text, bench_sha256, software_version, turntable_idn, star_simulator_idn, sensor_model, "
    "sensor_serial, sensor_frame_rate_hz, sensor_exposure_us, operator_name, notes, started_utc, ended_utc, "
    "status, status_reason";

Result<SessionRecord> readSession(const pg::Rows& rows, int r) {
  SessionRecord s;
  s.id = rows.integer(r, 0);
  s.uuid = rows.text(r, 1);
  s.info.benchName = rows.text(r, 2);
  s.info.host = rows.text(r, 3);
  s.info.campaignFileName = rows.text(r, 4);
  s.info.campaignText = rows.text(r, 5);
  s.campaignSha256 = rows.text(r, 6);
  s.info.benchFileName = rows.text(r, 7);
  s.info.benchText = rows.text(r, 8);
  s.benchSha256 = rows.text(r, 9);
  s.info.softwareVersion = rows.text(r, 10);
  s.info.turntableIdn = rows.text(r, 11);
  s.info.starSimulatorIdn = rows.text(r, 12);
  s.info.sensor.model = rows.text(r, 13);
  s.info.sensor.serial = rows.text(r, 14);
  s.info.sensor.frameRateHz = rows.real(r, 15);
  s.info.sensor.exposureUs = rows.integer(r, 16);
  s.info.operatorName = rows.text(r, 17);
  s.info.notes = rows.text(r, 18);
  s.info.startedUtc = rows.text(r, 19);
  s.endedUtc = rows.optionalText(r, 20);
  auto status = parseSessionStatus(rows.text(r, 21));
  if (!status) return tl::unexpected(status.error());
  s.status = *status;
  s.statusReason = rows.text(r, 22);
  return s;
}

class ArchiveReader final : public SessionReader {
 public:
  explicit ArchiveReader(pg::Connection connection) : connection_(std::move(connection)) {}

  const std::string& path() const override { return connection_.name(); }

  Status checkSession(SessionId id) const override {
    auto rows = connection_.query(
        "SELECT min(id), max(id), count(*), count(*) FILTER (WHERE id = $1) FROM starbench.sessions",
        {std::to_string(id)});
    if (!rows) return tl::unexpected(rows.error());
    if (rows->integer(0, 3) > 0) return {};
    const std::int64_t count = rows->integer(0, 2);
    if (count == 0) return fail(Errc::NotFound, fmt::format("no session {}: {} has no sessions", id, path()));
    return fail(Errc::NotFound, fmt::format("no session {} in {}; its {} sessions are numbered {}..{}", id,
                                            path(), count, rows->integer(0, 0), rows->integer(0, 1)));
  }

  Result<std::vector<SessionRecord>> sessions() const override {
    auto rows =
        connection_.query(fmt::format("SELECT {} FROM starbench.sessions ORDER BY id", kSessionColumns));
    if (!rows) return tl::unexpected(rows.error());
    std::vector<SessionRecord> records;
    for (int r = 0; r < rows->size(); ++r) {
      auto s = readSession(*rows, r);
      if (!s) return tl::unexpected(s.error());
      records.push_back(std::move(*s));
    }
    return records;
  }

  Result<SessionRecord> session(SessionId id) const override {
    auto rows =
        connection_.query(fmt::format("SELECT {} FROM starbench.sessions WHERE id = $1", kSessionColumns),
                          {std::to_string(id)});
    if (!rows) return tl::unexpected(rows.error());
    if (rows->size() == 0) {
      if (auto missing = checkSession(id); !missing) return tl::unexpected(missing.error());
      return fail(Errc::NotFound, fmt::format("{}: no session {}", path(), id));
    }
    return readSession(*rows, 0);
  }

  Result<SessionSummary> summary(SessionId id) const override {
    auto transaction = pg::Transaction::begin(connection_, "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY");
    if (!transaction) return tl::unexpected(transaction.error());
    auto record = session(id);
    if (!record) return tl::unexpected(record.error());
    SessionSummary summary;
    summary.session = std::move(*record);
    auto rows = connection_.query(
        "SELECT (SELECT count(*) FROM starbench.sequences WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.positions WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.positions WHERE session_uuid = $1 AND status = 'complete'), "
        "(SELECT count(*) FROM starbench.positions WHERE session_uuid = $1 AND status = 'failed'), "
        "(SELECT count(*) FROM starbench.samples WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.raw_windows WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.health_frames WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.link_counters WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.clock_estimates WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.events WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.analysis_results WHERE session_uuid = $1), "
        "(SELECT count(*) FROM starbench.analysis_runs WHERE session_uuid = $1)",
        {summary.session.uuid});
    if (!rows) return tl::unexpected(rows.error());
    std::int64_t* into[] = {&summary.sequences,         &summary.positions,
                            &summary.positionsComplete, &summary.positionsFailed,
                            &summary.samples,           &summary.rawWindows,
                            &summary.healthFrames,      &summary.linkCounterSnapshots,
                            &summary.clockEstimates,    &summary.events,
                            &summary.analysisResults,   &summary.analysisRuns};
    for (int c = 0; c < 12; ++c) *into[c] = rows->integer(0, c);
    if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
    return summary;
  }

  Status forEachSequence(SessionId session,
                         const std::function<Status(SequenceSummary&&)>& onSequence) const override {
    auto transaction = pg::Transaction::begin(connection_, "BEGIN ISOLATION LEVEL REPEATABLE READ READ ONLY");
    if (!transaction) return tl::unexpected(transaction.error());
    auto record = this->session(session);
    if (!record) return tl::unexpected(record.error());
    const std::string& uuid = record->uuid;
    auto sequences = connection_.query(
        "SELECT id, ordinal, procedure_name, scanned_axis, parameters_json FROM starbench.sequences WHERE "
        "session_uuid = $1 ORDER BY ordinal",
        {uuid});
    if (!sequences) return tl::unexpected(sequences.error());
    for (int q = 0; q < sequences->size(); ++q) {
      SequenceSummary summary;
      summary.sequence.id = sequences->integer(q, 0);
      summary.sequence.info = SequenceInfo{session, sequences->integer(q, 1), sequences->text(q, 2),
                                           sequences->text(q, 3), sequences->text(q, 4)};
      const std::string ordinal = std::to_string(summary.sequence.info.ordinal);
      auto positions = connection_.query(
          "SELECT id, ordinal, commanded_outer_deg, commanded_inner_deg, readback_outer_deg, "
          "readback_inner_deg, "
          "star_magnitude, star_band_lo_nm, star_band_hi_nm, star_status_bits, settle_time_ns, "
          "started_host_ns, "
          "finished_host_ns, status, attempts FROM starbench.positions WHERE session_uuid = $1 AND "
          "sequence_ordinal = $2 ORDER BY ordinal",
          {uuid, ordinal});
      if (!positions) return tl::unexpected(positions.error());
      std::map<std::int64_t, std::size_t> byOrdinal;
      for (int r = 0; r < positions->size(); ++r) {
        StoredPosition p;
        p.id = positions->integer(r, 0);
        PositionRecord& x = p.record;
        x.sequenceId = summary.sequence.id;
        x.ordinal = positions->integer(r, 1);
        x.commandedOuterDeg = positions->real(r, 2);
        x.commandedInnerDeg = positions->real(r, 3);
        x.readbackOuterDeg = positions->optionalReal(r, 4);
        x.readbackInnerDeg = positions->optionalReal(r, 5);
        x.starMagnitude = positions->optionalReal(r, 6);
        x.starBandLoNm = positions->optionalInteger(r, 7);
        x.starBandHiNm = positions->optionalInteger(r, 8);
        x.starStatusBits = positions->optionalInteger(r, 9);
        x.settleTimeNs = positions->integer(r, 10);
        x.startedHostNs = positions->integer(r, 11);
        x.finishedHostNs = positions->integer(r, 12);
        auto status = parsePositionStatus(positions->text(r, 13));
        if (!status) return tl::unexpected(status.error());
        x.status = *status;
        x.attempts = positions->integer(r, 14);
        byOrdinal[x.ordinal] = summary.positions.size();
        summary.positions.push_back(PositionSummary{std::move(p), {}});
      }
      auto samples = connection_.query(
          "SELECT position_ordinal, x_px, y_px FROM starbench.samples WHERE session_uuid = $1 AND "
          "sequence_ordinal = $2 ORDER BY position_ordinal, sample_index",
          {uuid, ordinal});
      if (!samples) return tl::unexpected(samples.error());
      std::vector<SampleRecord> buffer;
      for (int r = 0; r <= samples->size(); ++r) {
        const bool boundary =
            r == samples->size() || (r > 0 && samples->integer(r, 0) != samples->integer(r - 1, 0));
        if (boundary && r > 0) {
          const auto at = byOrdinal.find(samples->integer(r - 1, 0));
          if (at == byOrdinal.end()) {
            return fail(Errc::Storage,
                        fmt::format("{}: session {} sequence {}: samples of position {}, which the "
                                    "archive does not list",
                                    path(), session, ordinal, samples->integer(r - 1, 0)));
          }
          summary.positions[at->second].stats = summarize(buffer);
          buffer.clear();
        }
        if (r == samples->size()) break;
        SampleRecord s;
        s.xPx = samples->real(r, 1);
        s.yPx = samples->real(r, 2);
        buffer.push_back(s);
      }
      if (auto done = onSequence(std::move(summary)); !done) return done;
    }
    return transaction->commit();
  }

  Result<std::vector<SampleRecord>> samples(PositionId position) const override {
    auto rows = connection_.query(
        "SELECT s.sample_index, s.frame_counter, s.sensor_time_us, s.host_time_ns, s.exposure_us, "
        "s.sensor_status, "
        "s.star_count, s.x_px, s.y_px, s.grey_sum, s.peak, s.pixel_count, s.flags FROM starbench.samples s "
        "JOIN "
        "starbench.positions p ON p.session_uuid = s.session_uuid AND p.sequence_ordinal = "
        "s.sequence_ordinal AND "
        "p.ordinal = s.position_ordinal WHERE p.id = $1 ORDER BY s.sample_index",
        {std::to_string(position)});
    if (!rows) return tl::unexpected(rows.error());
    std::vector<SampleRecord> out;
    out.reserve(static_cast<std::size_t>(rows->size()));
    for (int r = 0; r < rows->size(); ++r) {
      SampleRecord s;
      s.index = rows->integer(r, 0);
      s.frameCounter = static_cast<std::uint32_t>(rows->integer(r, 1));
      s.sensorTimeUs = static_cast<std::uint64_t>(rows->integer(r, 2));
      s.hostTimeNs = rows->integer(r, 3);
      s.exposureUs = static_cast<std::uint32_t>(rows->integer(r, 4));
      s.sensorStatus = static_cast<std::uint16_t>(rows->integer(r, 5));
      s.starCount = static_cast<std::uint32_t>(rows->integer(r, 6));
      s.xPx = rows->real(r, 7);
      s.yPx = rows->real(r, 8);
      s.greySum = static_cast<std::uint32_t>(rows->integer(r, 9));
      s.peak = static_cast<std::uint16_t>(rows->integer(r, 10));
      s.pixelCount = static_cast<std::uint8_t>(rows->integer(r, 11));
      s.flags = static_cast<std::uint8_t>(rows->integer(r, 12));
      out.push_back(s);
    }
    return out;
  }

  Result<std::vector<AnalysisResultRecord>> analysisResults(SessionId session) const override {
    auto record = this->session(session);
    if (!record) return tl::unexpected(record.error());
    auto rows = connection_.query(
        "SELECT r.source_id, q.id, r.kind, r.result_json, r.created_utc FROM starbench.analysis_results r "
        "LEFT "
        "JOIN starbench.sequences q ON q.session_uuid = r.session_uuid AND q.ordinal = r.sequence_ordinal "
        "WHERE "
        "r.session_uuid = $1 ORDER BY r.source_id",
        {record->uuid});
    if (!rows) return tl::unexpected(rows.error());
    std::vector<AnalysisResultRecord> out;
    for (int r = 0; r < rows->size(); ++r) {
      out.push_back(AnalysisResultRecord{rows->integer(r, 0), rows->optionalInteger(r, 1), rows->text(r, 2),
                                         rows->text(r, 3), rows->text(r, 4)});
    }
    return out;
  }

  Result<std::vector<AnalysisRunRecord>> analysisRuns(SessionId session) const override {
    auto record = this->session(session);
    if (!record) return tl::unexpected(record.error());
    auto rows = connection_.query(
        "SELECT id, created_utc, software_version, options_json, result_json, result_schema, model_source "
        "FROM "
        "starbench.analysis_runs WHERE session_uuid = $1 ORDER BY source_id",
        {record->uuid});
    if (!rows) return tl::unexpected(rows.error());
    std::vector<AnalysisRunRecord> out;
    for (int r = 0; r < rows->size(); ++r) {
      AnalysisRunRecord run;
      run.id = rows->integer(r, 0);
      run.sessionId = session;
      run.createdUtc = rows->text(r, 1);
      run.softwareVersion = rows->text(r, 2);
      run.optionsJson = rows->text(r, 3);
      run.resultJson = rows->text(r, 4);
      run.resultSchema = static_cast<int>(rows->integer(r, 5));
      run.modelSource = rows->text(r, 6);
      out.push_back(std::move(run));
    }
    return out;
  }

  bool offersEventsAndRunPoints() const override { return true; }

  Result<std::vector<StoredEvent>> events(SessionId session) const override {
    auto record = this->session(session);
    if (!record) return tl::unexpected(record.error());
    // Ordered as the file orders them (host time, then the file's row id), and naming positions by
    // the file's row id as the archive's export does, so a report made from the archive lists them
    // as the one made from the file.
    auto rows = connection_.query(
        "SELECT e.source_id, p.source_id, e.host_time_ns, e.severity, e.kind, e.device, e.message, e.action "
        "FROM starbench.events e LEFT JOIN starbench.positions p ON p.session_uuid = e.session_uuid AND "
        "p.sequence_ordinal = e.sequence_ordinal AND p.ordinal = e.position_ordinal "
        "WHERE e.session_uuid = $1 ORDER BY e.host_time_ns, e.source_id",
        {record->uuid});
    if (!rows) return tl::unexpected(rows.error());
    std::vector<StoredEvent> out;
    out.reserve(static_cast<std::size_t>(rows->size()));
    for (int r = 0; r < rows->size(); ++r) {
      StoredEvent e;
      e.id = rows->integer(r, 0);
      e.positionId = rows->optionalInteger(r, 1);
      e.event.hostTimeNs = rows->integer(r, 2);
      auto severity = parseSeverity(rows->text(r, 3));
      if (!severity) return tl::unexpected(severity.error());
      e.event.severity = *severity;
      e.event.kind = rows->text(r, 4);
      e.event.device = rows->text(r, 5);
      e.event.message = rows->text(r, 6);
      auto action = parseEventAction(rows->text(r, 7));
      if (!action) return tl::unexpected(action.error());
      e.event.action = *action;
      out.push_back(std::move(e));
    }
    return out;
  }

  // `run` is the archive's id of the run (analysisRuns() hands those out); its points name the
  // archive's sequence ids, as forEachSequence() does.
  Result<AnalysisRunPoints> analysisRunPoints(AnalysisRunId run) const override {
    const std::string id = std::to_string(run);
    auto found = connection_.query("SELECT count(*) FROM starbench.analysis_runs WHERE id = $1", {id});
    if (!found) return tl::unexpected(found.error());
    if (found->integer(0, 0) == 0) {
      return fail(Errc::NotFound, fmt::format("{}: no analysis run {}", path(), run));
    }
    AnalysisRunPoints points;
    auto scurve = connection_.query(
        "SELECT q.id, sp.position_ordinal, sp.commanded_deg, sp.true_px, sp.true_subpixel, sp.measured_px, "
        "sp.error_px, sp.fitted_px, sp.compensated_error_px, sp.compensated_given_model_error_px "
        "FROM starbench.analysis_scurve_points sp "
        "JOIN starbench.analysis_runs r ON r.session_uuid = sp.session_uuid AND r.source_id = "
        "sp.run_source_id "
        "JOIN starbench.sequences q ON q.session_uuid = sp.session_uuid AND q.ordinal = sp.sequence_ordinal "
        "WHERE r.id = $1 ORDER BY sp.sequence_ordinal, sp.position_ordinal",
        {id});
    if (!scurve) return tl::unexpected(scurve.error());
    for (int r = 0; r < scurve->size(); ++r) {
      points.scurve.push_back(ScurvePointRow{scurve->integer(r, 0), scurve->integer(r, 1), scurve->real(r, 2),
                                             scurve->real(r, 3), scurve->real(r, 4), scurve->real(r, 5),
                                             scurve->real(r, 6), scurve->real(r, 7), scurve->real(r, 8),
                                             scurve->optionalReal(r, 9)});
    }
    auto grid = connection_.query(
        "SELECT q.id, g.position_ordinal, g.outer_deg, g.inner_deg, g.residual_x_px, g.residual_y_px, "
        "g.accuracy_x_arcsec, g.accuracy_y_arcsec, g.residual_after_x_px, g.residual_after_y_px, "
        "g.accuracy_after_x_arcsec, g.accuracy_after_y_arcsec FROM starbench.analysis_grid_points g "
        "JOIN starbench.analysis_runs r ON r.session_uuid = g.session_uuid AND r.source_id = g.run_source_id "
        "JOIN starbench.sequences q ON q.session_uuid = g.session_uuid AND q.ordinal = g.sequence_ordinal "
        "WHERE r.id = $1 ORDER BY g.sequence_ordinal, g.position_ordinal",
        {id});
    if (!grid) return tl::unexpected(grid.error());
    for (int r = 0; r < grid->size(); ++r) {
      points.grid.push_back(GridPointRow{
          grid->integer(r, 0), grid->integer(r, 1), grid->real(r, 2), grid->real(r, 3), grid->real(r, 4),
          grid->real(r, 5), grid->real(r, 6), grid->real(r, 7), grid->optionalReal(r, 8),
          grid->optionalReal(r, 9), grid->optionalReal(r, 10), grid->optionalReal(r, 11)});
    }
    return points;
  }

  Result<std::vector<std::filesystem::path>> writeCsv(SessionId session,
                                                      const std::filesystem::path& directory,
                                                      const CsvExportOptions& options) const override {
    return exportCsv(connection_, session, directory, options);
  }

 private:
  mutable pg::Connection connection_;  // a query changes libpq's state, not what is read
};

}  // namespace

Result<std::unique_ptr<SessionReader>> openReader(const std::string& url) {
  auto connection = pg::Connection::connect(url);
  if (!connection) return tl::unexpected(connection.error());
  auto version = schema::version(*connection);
  if (!version) return tl::unexpected(version.error());
  if (*version < kArchiveSchemaVersion) {
    if (*version == 0) {
      return fail(Errc::Storage, fmt::format("{}: no starbench archive there; run `starbench archive init "
                                             "--to URL` once",
                                             connection->name()));
    }
    return fail(
        Errc::Storage,
        fmt::format("{}: the archive's schema is at version {}, this program needs {}: run `starbench "
                    "archive init --to URL` to upgrade it in place",
                    connection->name(), *version, kArchiveSchemaVersion));
  }
  return std::unique_ptr<SessionReader>(std::make_unique<ArchiveReader>(std::move(*connection)));
}

}  // namespace sb::db::archive
