// The store's analysis runs (schema v3): a run of the per-session analysis with the points of
// every analysed scan and grid, written in one transaction and read back per session and per run.

#include <fmt/format.h>

#include <cmath>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "db/store.h"
#include "sqlite.h"
#include "store_internal.h"

namespace sb::db {
namespace {

using sqlite::Statement;

// The first value of a row that is not finite, by column name; SQLite would store NaN as NULL
// and report a NOT NULL failure without saying which row.
struct NamedValue {
  const char* column;
  std::optional<double> value;
};

template <std::size_t N>
std::optional<std::string> nonFinite(const NamedValue (&values)[N]) {
  for (const NamedValue& v : values) {
    if (v.value && !std::isfinite(*v.value)) return fmt::format("{} = {} is not finite", v.column, *v.value);
  }
  return std::nullopt;
}

std::optional<std::string> checkRow(const ScurvePointRow& p) {
  const NamedValue values[] = {{"commanded_deg", p.commandedDeg},
                               {"true_px", p.truePx},
                               {"true_subpixel", p.trueSubPixel},
                               {"measured_px", p.measuredPx},
                               {"error_px", p.errorPx},
                               {"fitted_px", p.fittedPx},
                               {"compensated_error_px", p.compensatedErrorPx},
                               {"compensated_given_model_error_px", p.compensatedGivenModelErrorPx}};
  if (auto bad = nonFinite(values)) return bad;
  if (!(p.trueSubPixel >= 0.0 && p.trueSubPixel < 1.0)) {
    return fmt::format("true_subpixel = {} is outside [0, 1)", p.trueSubPixel);
  }
  return std::nullopt;
}

std::optional<std::string> checkRow(const GridPointRow& p) {
  const NamedValue values[] = {{"outer_deg", p.outerDeg},
                               {"inner_deg", p.innerDeg},
                               {"residual_x_px", p.residualXPx},
                               {"residual_y_px", p.residualYPx},
                               {"accuracy_x_arcsec", p.accuracyXArcsec},
                               {"accuracy_y_arcsec", p.accuracyYArcsec},
                               {"residual_after_x_px", p.residualAfterXPx},
                               {"residual_after_y_px", p.residualAfterYPx},
                               {"accuracy_after_x_arcsec", p.accuracyAfterXArcsec},
                               {"accuracy_after_y_arcsec", p.accuracyAfterYArcsec}};
  return nonFinite(values);
}

// Every row checked before the first insert, so that a refusal names the row rather than a
// constraint; `sequences` are the session's sequence ids.
template <class Row>
Status checkRows(std::span<const Row> rows, const std::set<SequenceId>& sequences, std::string_view table,
                 std::string_view where) {
  std::set<std::pair<SequenceId, std::int64_t>> seen;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const Row& row = rows[i];
    const std::string what = fmt::format("{}: {} row {} (sequence id {}, position {})", where, table, i,
                                         row.sequenceId, row.positionOrdinal);
    if (sequences.count(row.sequenceId) == 0) {
      return fail(Errc::InvalidArgument, fmt::format("{}: the sequence is not in this session", what));
    }
    if (!seen.insert({row.sequenceId, row.positionOrdinal}).second) {
      return fail(Errc::InvalidArgument, fmt::format("{}: a second row for the same position", what));
    }
    if (auto bad = checkRow(row)) return fail(Errc::InvalidArgument, fmt::format("{}: {}", what, *bad));
  }
  return {};
}

Result<std::set<SequenceId>> sessionSequences(sqlite::Connection& connection, SessionId session) {
  auto statement = connection.prepare("SELECT id FROM sequences WHERE session_id = ?1");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, session);
  std::set<SequenceId> ids;
  auto status = detail::forEachRow(*statement, [&](const Statement& row) -> Status {
    ids.insert(row.columnInt(0));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return ids;
}

Status insertScurvePoints(sqlite::Connection& connection, AnalysisRunId run,
                          std::span<const ScurvePointRow> points) {
  auto statement = connection.prepare(
      "INSERT INTO analysis_scurve_points (run_id, sequence_id, position_ordinal, commanded_deg, true_px, "
      "true_subpixel, measured_px, error_px, fitted_px, compensated_error_px, "
      "compensated_given_model_error_px) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11)");
  if (!statement) return tl::unexpected(statement.error());
  for (const ScurvePointRow& p : points) {
    statement->bind(1, run)
        .bind(2, p.sequenceId)
        .bind(3, p.positionOrdinal)
        .bind(4, p.commandedDeg)
        .bind(5, p.truePx)
        .bind(6, p.trueSubPixel)
        .bind(7, p.measuredPx)
        .bind(8, p.errorPx)
        .bind(9, p.fittedPx)
        .bind(10, p.compensatedErrorPx)
        .bind(11, p.compensatedGivenModelErrorPx);
    if (auto status = statement->run(); !status) return status;
  }
  return {};
}

Status insertGridPoints(sqlite::Connection& connection, AnalysisRunId run,
                        std::span<const GridPointRow> points) {
  auto statement = connection.prepare(
      "INSERT INTO analysis_grid_points (run_id, sequence_id, position_ordinal, outer_deg, inner_deg, "
      "residual_x_px, residual_y_px, accuracy_x_arcsec, accuracy_y_arcsec, residual_after_x_px, "
      "residual_after_y_px, accuracy_after_x_arcsec, accuracy_after_y_arcsec) "
      "VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13)");
  if (!statement) return tl::unexpected(statement.error());
  for (const GridPointRow& p : points) {
    statement->bind(1, run)
        .bind(2, p.sequenceId)
        .bind(3, p.positionOrdinal)
        .bind(4, p.outerDeg)
        .bind(5, p.innerDeg)
        .bind(6, p.residualXPx)
        .bind(7, p.residualYPx)
        .bind(8, p.accuracyXArcsec)
        .bind(9, p.accuracyYArcsec)
        .bind(10, p.residualAfterXPx)
        .bind(11, p.residualAfterYPx)
        .bind(12, p.accuracyAfterXArcsec)
        .bind(13, p.accuracyAfterYArcsec);
    if (auto status = statement->run(); !status) return status;
  }
  return {};
}

}  // namespace

Result<AnalysisRunId> Store::addAnalysisRun(SessionId session, const AnalysisRunRecord& run,
                                            std::span<const ScurvePointRow> scurvePoints,
                                            std::span<const GridPointRow> gridPoints) {
  if (auto status = detail::refuseReadOnly(*this, "add an analysis run"); !status)
    return tl::unexpected(status.error());
  const std::string where = fmt::format("{}: session {} analysis run", path(), session);
  if (run.resultSchema < 1) {
    return fail(Errc::InvalidArgument,
                fmt::format("{}: result schema {} is not >= 1", where, run.resultSchema));
  }
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Immediate);
  if (!transaction) return tl::unexpected(transaction.error());
  auto found = detail::exists(connection(), "SELECT 1 FROM sessions WHERE id = ?1", session);
  if (!found) return tl::unexpected(found.error());
  if (!*found) return fail(Errc::NotFound, fmt::format("{}: no such session", where));
  for (const auto& [text, column] :
       {std::pair{&run.optionsJson, "options_json"}, std::pair{&run.resultJson, "result_json"}}) {
    auto valid = detail::isValidJson(connection(), *text);
    if (!valid) return tl::unexpected(valid.error());
    if (!*valid) return fail(Errc::InvalidArgument, fmt::format("{}: {} is not valid JSON", where, column));
  }
  auto sequences = sessionSequences(connection(), session);
  if (!sequences) return tl::unexpected(sequences.error());
  if (auto status = checkRows(scurvePoints, *sequences, "S-curve point", where); !status)
    return tl::unexpected(status.error());
  if (auto status = checkRows(gridPoints, *sequences, "grid point", where); !status)
    return tl::unexpected(status.error());

  auto statement = connection().prepare(
      "INSERT INTO analysis_runs (session_id, created_utc, software_version, options_json, result_json, "
      "result_schema, model_source) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7)");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, session)
      .bind(2, run.createdUtc.empty() ? utcNowIso8601() : run.createdUtc)
      .bind(3, run.softwareVersion)
      .bind(4, run.optionsJson)
      .bind(5, run.resultJson)
      .bind(6, run.resultSchema)
      .bind(7, run.modelSource);
  if (auto status = statement->run(); !status) return tl::unexpected(status.error());
  const AnalysisRunId id = connection().lastInsertRowId();
  if (auto status = insertScurvePoints(connection(), id, scurvePoints); !status)
    return tl::unexpected(status.error());
  if (auto status = insertGridPoints(connection(), id, gridPoints); !status)
    return tl::unexpected(status.error());
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return id;
}

Result<std::vector<AnalysisRunRecord>> Store::analysisRuns(SessionId session) const {
  std::vector<AnalysisRunRecord> runs;
  if (schemaVersion() < 3) return runs;  // an archive opened read-only as it is: no runs table yet
  auto statement = connection().prepare(
      "SELECT id, session_id, created_utc, software_version, options_json, result_json, result_schema, "
      "model_source FROM analysis_runs WHERE session_id = ?1 ORDER BY id");
  if (!statement) return tl::unexpected(statement.error());
  statement->bind(1, session);
  auto status = detail::forEachRow(*statement, [&](const Statement& row) -> Status {
    AnalysisRunRecord run;
    run.id = row.columnInt(0);
    run.sessionId = row.columnInt(1);
    run.createdUtc = row.columnText(2);
    run.softwareVersion = row.columnText(3);
    run.optionsJson = row.columnText(4);
    run.resultJson = row.columnText(5);
    run.resultSchema = static_cast<int>(row.columnInt(6));
    run.modelSource = row.columnText(7);
    runs.push_back(std::move(run));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return runs;
}

Result<AnalysisRunPoints> Store::analysisRunPoints(AnalysisRunId run) const {
  const auto missing = [&] {
    return fail(Errc::NotFound, fmt::format("{}: no analysis run {}", path(), run));
  };
  if (schemaVersion() < 3) return missing();
  auto transaction = sqlite::Transaction::begin(connection(), sqlite::Transaction::Kind::Deferred);
  if (!transaction) return tl::unexpected(transaction.error());
  auto found = detail::exists(connection(), "SELECT 1 FROM analysis_runs WHERE id = ?1", run);
  if (!found) return tl::unexpected(found.error());
  if (!*found) return missing();
  AnalysisRunPoints points;
  {
    auto statement = connection().prepare(
        "SELECT sequence_id, position_ordinal, commanded_deg, true_px, true_subpixel, measured_px, error_px, "
        "fitted_px, compensated_error_px, compensated_given_model_error_px FROM analysis_scurve_points "
        "WHERE run_id = ?1 ORDER BY sequence_id, position_ordinal");
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, run);
    auto status = detail::forEachRow(*statement, [&](const Statement& row) -> Status {
      points.scurve.push_back(ScurvePointRow{row.columnInt(0), row.columnInt(1), row.columnDouble(2),
                                             row.columnDouble(3), row.columnDouble(4), row.columnDouble(5),
                                             row.columnDouble(6), row.columnDouble(7), row.columnDouble(8),
                                             row.columnOptionalDouble(9)});
      return {};
    });
    if (!status) return tl::unexpected(status.error());
  }
  {
    auto statement = connection().prepare(
        "SELECT sequence_id, position_ordinal, outer_deg, inner_deg, residual_x_px, residual_y_px, "
        "accuracy_x_arcsec, accuracy_y_arcsec, residual_after_x_px, residual_after_y_px, "
        "accuracy_after_x_arcsec, accuracy_after_y_arcsec FROM analysis_grid_points WHERE run_id = ?1 "
        "ORDER BY sequence_id, position_ordinal");
    if (!statement) return tl::unexpected(statement.error());
    statement->bind(1, run);
    auto status = detail::forEachRow(*statement, [&](const Statement& row) -> Status {
      points.grid.push_back(GridPointRow{
          row.columnInt(0), row.columnInt(1), row.columnDouble(2), row.columnDouble(3), row.columnDouble(4),
          row.columnDouble(5), row.columnDouble(6), row.columnDouble(7), row.columnOptionalDouble(8),
          row.columnOptionalDouble(9), row.columnOptionalDouble(10), row.columnOptionalDouble(11)});
      return {};
    });
    if (!status) return tl::unexpected(status.error());
  }
  if (auto status = transaction->commit(); !status) return tl::unexpected(status.error());
  return points;
}

}  // namespace sb::db
