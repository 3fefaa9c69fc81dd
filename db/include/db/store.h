#pragma once
// The SQLite session store: one file holds any number of sessions (campaign runs) with their
// sequences, positions, samples, raw windows, health frames, link counters, clock estimates,
// events, analysis results and analysis runs. Schema and file behaviour: docs/store.md.
//
// A Store is one connection, used by one thread at a time. Writing a running session's
// measurements goes through SessionWriter (its own connection and thread); Store does the
// rest: sessions, sequences, analysis results and every reader. Other processes (the sqlite3
// shell, a second starbench) may read the file while it is being written (WAL).

#include <compare>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/result.h"
#include "db/records.h"
#include "db/session_reader.h"

namespace sb::db {

namespace sqlite {
class Connection;
}

inline constexpr int kSchemaVersion = 5;  // PRAGMA user_version written by the latest migration

enum class OpenMode {
  CreateOrOpen,  // create the file if missing; migrate an older schema
  OpenExisting,  // refuse a missing file; migrate an older schema
};

// Identifies a position for resume: the plan's sequence ordinal and position ordinal.
struct PositionKey {
  std::int64_t sequenceOrdinal = 0;
  std::int64_t positionOrdinal = 0;
  friend auto operator<=>(const PositionKey&, const PositionKey&) = default;
};

struct SessionSummary {
  SessionRecord session;
  std::int64_t sequences = 0;
  std::int64_t positions = 0;
  std::int64_t positionsComplete = 0;
  std::int64_t positionsFailed = 0;
  std::int64_t samples = 0;
  std::int64_t rawWindows = 0;
  std::int64_t healthFrames = 0;
  std::int64_t linkCounterSnapshots = 0;
  std::int64_t clockEstimates = 0;
  std::int64_t events = 0;
  std::int64_t analysisResults = 0;
  std::int64_t analysisRuns = 0;  // 0 in a file older than schema 3
};

struct PositionSummary {
  StoredPosition position;
  SampleStats stats;
};

struct SequenceSummary {
  SequenceRecord sequence;
  std::vector<PositionSummary> positions;  // by ordinal
};

// One position of a session in the order it was first stored (row order): what a live view
// polls for. `index` is 0-based over the session and only grows while a writer adds positions (a
// failed position retried on resume is updated in place and keeps its index).
struct SessionPosition {
  std::int64_t index = 0;
  std::int64_t sequenceOrdinal = 0;
  StoredPosition position;
  SampleStats stats;
};

// How far a session has got, read in one transaction: what a live view shows beside its plot.
struct SessionProgress {
  std::int64_t positions = 0;  // stored, complete or failed
  std::int64_t positionsComplete = 0;
  std::int64_t positionsFailed = 0;
  std::int64_t samples = 0;
  std::optional<std::int64_t> firstStartedHostNs;  // on the runner's clock; absent with no position
  std::optional<std::int64_t> lastFinishedHostNs;
  std::int64_t warningEvents = 0;
  std::int64_t errorEvents = 0;
  std::vector<LinkCountersRecord> linkCounters;  // the latest snapshot of each link, by link name
};

// What claimSession() did.
struct LeaseClaim {
  bool tookOver = false;  // the previous holder was gone; an event says so
  std::string message;    // what was taken over from whom ("" when nothing was)
};
struct CsvExportOptions;  // db/csv_export.h

class Store final : public SessionReader {
 public:
  // Errors: Errc::NotFound (missing file with OpenExisting, missing directory), Errc::Permission
  // (location not writable), Errc::Storage (not an SQLite file, not a starbench store, a schema
  // newer than this program). Opening never modifies a file it refuses.
  static Result<Store> open(const std::filesystem::path& path, OpenMode mode = OpenMode::CreateOrOpen);
  // Never writes; takes a file of an older schema as it is (the readers know every version).
  static Result<Store> openReadOnly(const std::filesystem::path& path);

  Store(Store&&) noexcept;
  Store& operator=(Store&&) noexcept;
  ~Store();

  const std::string& path() const override;
  bool readOnly() const;
  int schemaVersion() const;  // of the file (a read-only store may be older than kSchemaVersion)

  // Ok when the session exists; else NotFound with a message a person can read: "no session 99
  // in FILE; sessions are 1..5" or "FILE has no sessions". Every reader of one session uses it.
  Status checkSession(SessionId id) const override;

  // The new session is `running` and leased to this process, in one transaction.
  Result<SessionId> createSession(const SessionInfo& info);
  // One writer per session: takes the session's lease for this process (already ours: ok). Held
  // by a live process (or one on another host): Errc::Storage, "session 3 is being written by PID
  // 1234 on host H since T". Held by a dead process of this host, or not held while the session
  // says running: taken over in the same transaction; a running session is stored interrupted
  // and a `lease_takeover` event is added to it.
  Result<LeaseClaim> claimSession(SessionId id);
  // Gives the lease back if this process holds it (else does nothing).
  Status releaseSession(SessionId id);
  // completed / aborted / failed / interrupted also set ended_utc; running / paused clear it (resume).
  Status setSessionStatus(SessionId id, SessionStatus status, std::string_view reason);
  Result<SequenceId> addSequence(const SequenceInfo& info);
  Result<std::int64_t> addAnalysisResult(SessionId session, std::optional<SequenceId> sequence,
                                         std::string_view kind, std::string_view resultJson);
  // A run of the per-session analysis and all its points, in one transaction: all stored or none.
  // Refused (Errc::InvalidArgument, naming the row) for JSON that is not valid, a result schema
  // < 1, a non-finite value, a sub-pixel phase outside [0, 1), a point of a sequence that is not
  // the session's, or two points of one position; Errc::NotFound for a missing session.
  Result<AnalysisRunId> addAnalysisRun(SessionId session, const AnalysisRunRecord& run,
                                       std::span<const ScurvePointRow> scurvePoints,
                                       std::span<const GridPointRow> gridPoints);

  // Positions stored with status complete, sorted; a resumed run skips these.
  Result<std::vector<PositionKey>> completedPositions(SessionId session) const;

  // Sessions with their lease; a running session whose writer is gone reads as Interrupted.
  Result<std::vector<SessionRecord>> sessions() const override;
  Result<SessionRecord> session(SessionId id) const override;   // checkSession()'s message when missing
  Result<SessionSummary> summary(SessionId id) const override;  // one read transaction: a consistent snapshot
  // The session's sequence rows alone, by ordinal (no positions read).
  Result<std::vector<SequenceRecord>> sequenceRecords(SessionId session) const;
  // The same sequences one at a time, in ordinal order, each with its positions and their
  // statistics: memory is bounded by the largest sequence, not the session. One read transaction
  // (a consistent snapshot while a writer commits). onSequence must not write through this Store
  // (the read transaction is open); an error it returns stops the walk and is returned.
  Status forEachSequence(SessionId session,
                         const std::function<Status(SequenceSummary&&)>& onSequence) const override;
  // In session_first_start.cpp.
  Result<std::optional<std::int64_t>> firstPositionStartNs(SessionId session) const override;
  Result<std::vector<SampleRecord>> samples(PositionId position) const override;  // by index
  Result<std::vector<WindowRecord>> windows(PositionId position) const;
  // What a replay gives back of a position besides its samples and windows (db/replay.h's
  // recorded positions): its health frames by host time, and the last link-counter snapshot and
  // clock estimate the runner stored with it (nullopt when it stored none).
  Result<std::vector<HealthRecord>> health(PositionId position) const;
  Result<std::optional<LinkCountersRecord>> lastLinkCounters(PositionId position) const;
  Result<std::optional<ClockEstimateRecord>> lastClockEstimate(PositionId position) const;
  // The adaptive settle decisions of a session's positions, by position id (none: fixed settling).
  Result<std::map<PositionId, SettleDecisionRecord>> settleDecisions(SessionId session) const;
  bool offersEventsAndRunPoints() const override { return true; }
  Result<std::vector<StoredEvent>> events(SessionId session) const override;  // by host time
  Result<std::vector<AnalysisResultRecord>> analysisResults(SessionId session) const override;
  // The session's analysis runs, oldest first (newest last); none in a file older than schema 3.
  Result<std::vector<AnalysisRunRecord>> analysisRuns(SessionId session) const override;
  // exportCsv(*this, ...).
  Result<std::vector<std::filesystem::path>> writeCsv(SessionId session,
                                                      const std::filesystem::path& directory,
                                                      const CsvExportOptions& options) const override;
  // A run's points; Errc::NotFound for a run that is not in the file.
  Result<AnalysisRunPoints> analysisRunPoints(AnalysisRunId run) const override;

  // The live view's reads (db/src/live_reads.cpp), each one short read transaction:
  // positions [first, first + limit) of the session in stored order with their statistics
  // (summarize(), as everywhere), and the session's progress. checkSession()'s error when missing.
  Result<std::vector<SessionPosition>> positionsSince(SessionId session, std::int64_t first,
                                                      std::int64_t limit) const;
  Result<SessionProgress> progress(SessionId session) const;

  // PRAGMA integrity_check: "ok" or SQLite's report.
  Result<std::string> integrityCheck() const;

 private:
  struct Impl;
  explicit Store(std::unique_ptr<Impl> impl);
  sqlite::Connection& connection() const;
  friend Result<std::vector<std::filesystem::path>> exportCsv(const Store& store, SessionId session,
                                                              const std::filesystem::path& directory,
                                                              const CsvExportOptions& options);

  std::unique_ptr<Impl> impl_;
};

// The current time as ISO-8601 UTC with milliseconds: "2026-12-13T11:34:59.123Z".
std::string utcNowIso8601();

// A random (version 4) UUID as lowercase text: "0f8fad5b-d9cb-469f-a165-70867728950e".
std::string newUuid();
// Whether `text` is a UUID in that form (lowercase, hyphenated, 36 characters).
bool isUuid(std::string_view text);

}  // namespace sb::db
