#pragma once
// What the reading commands (sessions, show, analyse, history) and the replay need of a store:
// implemented by the SQLite file (db::Store) and by the PostgreSQL archive (db/archive.h), so that
// one code path reads both and an analysis from the archive is the analysis from the file.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "db/records.h"

namespace sb::db {

struct SessionSummary;
struct SequenceSummary;
struct CsvExportOptions;

class SessionReader {
 public:
  virtual ~SessionReader() = default;
  // The file's path, or the archive's URL with its password redacted: what messages call it.
  virtual const std::string& path() const = 0;
  // Ok when the session exists; else NotFound naming the sessions there are.
  virtual Status checkSession(SessionId id) const = 0;
  virtual Result<std::vector<SessionRecord>> sessions() const = 0;
  virtual Result<SessionRecord> session(SessionId id) const = 0;
  virtual Result<SessionSummary> summary(SessionId id) const = 0;
  // The sequences in ordinal order, each with its positions and their statistics (summarize()
  // over the samples in index order), one consistent snapshot; an error onSequence returns stops
  // the walk and is returned.
  virtual Status forEachSequence(SessionId session,
                                 const std::function<Status(SequenceSummary&&)>& onSequence) const = 0;
  // All of them at once.
  Result<std::vector<SequenceSummary>> sequences(SessionId session) const;
  // The earliest start (positions.started_host_ns) of the session's positions, nullopt without
  // any: the origin of a streamed analysis' times (acquisition/session_records.h). The default
  // walks forEachSequence; the SQLite store asks for it alone.
  virtual Result<std::optional<std::int64_t>> firstPositionStartNs(SessionId session) const;
  // A position's samples by index (its id as forEachSequence gave it).
  virtual Result<std::vector<SampleRecord>> samples(PositionId position) const = 0;
  virtual Result<std::vector<AnalysisResultRecord>> analysisResults(SessionId session) const = 0;
  // Oldest first.
  virtual Result<std::vector<AnalysisRunRecord>> analysisRuns(SessionId session) const = 0;
  // The session's tables as CSV files (db/csv_export.h): from the archive the same bytes as from
  // the file the session was pushed from. Returns the files written.
  virtual Result<std::vector<std::filesystem::path>> writeCsv(SessionId session,
                                                              const std::filesystem::path& directory,
                                                              const CsvExportOptions& options) const = 0;

  // A session's events (by host time) and an analysis run's points: a reader may lack a query for
  // them (a test's, a future one). offersEventsAndRunPoints() says whether the two answer;
  // the defaults fail with Errc::NotFound naming the reader, so a caller can do without them.
  virtual bool offersEventsAndRunPoints() const { return false; }
  virtual Result<std::vector<StoredEvent>> events(SessionId session) const;
  virtual Result<AnalysisRunPoints> analysisRunPoints(AnalysisRunId run) const;

 protected:
  SessionReader() = default;
  SessionReader(const SessionReader&) = default;
  SessionReader& operator=(const SessionReader&) = default;
};

}  // namespace sb::db
