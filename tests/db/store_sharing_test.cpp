// Stores shared between processes and kept as archives: the one-writer lease (a second writer is
// refused naming the holder, a dead holder's lease is taken over as an event), creation and
// migration by several processes at once, the upgrade of a version-1 file with data in it, an
// archived store in a read-only directory, the files a kill -9 leaves, and readable messages for
// session ids that do not exist.
//
// Read-only directories: the tests run as root in CI and chmod does not stop root, so the reader
// runs in a forked child that drops to the unprivileged user nobody (setgid/setuid 65534) before it
// opens the store; as an ordinary user the child simply keeps its identity. Either way the
// directory really is unwritable for the process that reads.

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "db/csv_export.h"
#include "db/session_writer.h"
#include "db/store.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::patternBatch;
using testing::TempDir;

constexpr uid_t kNobody = 65534;

// Runs `body` in a forked child and returns its exit code (-signal when killed). The child never
// returns into the test framework.
int inChild(const std::function<int()>& body, bool asNobody = false) {
  const pid_t child = fork();
  if (child == 0) {
    if (asNobody && geteuid() == 0 && (setgid(kNobody) != 0 || setuid(kNobody) != 0)) _exit(100);
    _exit(body());
  }
  int status = 0;
  waitpid(child, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
}

// Loads a fixture of tests/db/data: store-v1.sql (written by the landed schema 1) or store-v2.sql
// (the same upgraded by the landed migration 2).
void loadFixture(const std::filesystem::path& path, const std::string& name) {
  // STARBENCH_SOURCE_DIR under ctest; otherwise this file's own location.
  const char* sourceDir = std::getenv("STARBENCH_SOURCE_DIR");
  const std::filesystem::path here = sourceDir && *sourceDir
                                         ? std::filesystem::path(sourceDir) / "tests" / "db"
                                         : std::filesystem::path(__FILE__).parent_path();
  std::ifstream in(here / "data" / name);
  ASSERT_TRUE(in) << "missing tests/db/data/" << name;
  std::stringstream sql;
  sql << in.rdbuf();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.str().c_str(), nullptr, nullptr, &message);
  const std::string text = message != nullptr ? message : "";
  sqlite3_free(message);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << text;
}

void loadVersionOne(const std::filesystem::path& path) {
  loadFixture(path, "store-v1.sql");
}

std::int64_t count(const std::filesystem::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* statement = nullptr;
  std::int64_t value = -1;
  if (sqlite3_prepare_v2(db, sql.c_str(), -1, &statement, nullptr) == SQLITE_OK &&
      sqlite3_step(statement) == SQLITE_ROW) {
    value = sqlite3_column_int64(statement, 0);
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return value;
}

bool hasEvent(const Store& store, SessionId session, const std::string& kind) {
  auto events = store.events(session);
  if (!events) return false;
  for (const auto& e : *events) {
    if (e.event.kind == kind) return true;
  }
  return false;
}

// A child that holds `session`'s lease until the parent writes to `release`.
struct Holder {
  pid_t pid = -1;
  int release = -1;
};

Holder holdLease(const std::filesystem::path& path, SessionId session) {
  int ready[2];
  int release[2];
  if (pipe(ready) != 0 || pipe(release) != 0) return {};
  const pid_t child = fork();
  if (child == 0) {
    close(ready[0]);
    close(release[1]);
    auto store = Store::open(path, OpenMode::OpenExisting);
    if (!store || !store->claimSession(session)) _exit(2);
    if (!store->setSessionStatus(session, SessionStatus::Running, "resumed")) _exit(4);  // as the runner does
    const char r = 'r';
    if (write(ready[1], &r, 1) != 1) _exit(3);
    char c = 0;
    (void)!read(release[0], &c, 1);
    _exit(0);  // without giving the lease back, as a killed writer would
  }
  close(ready[1]);
  close(release[0]);
  char r = 0;
  if (read(ready[0], &r, 1) != 1) r = 0;
  close(ready[0]);
  return Holder{r == 'r' ? child : -1, release[1]};
}

TEST(StoreMigration, AVersionOneFileWithDataIsUpgradedKeepingEveryRowAndKey) {
  TempDir dir;
  const auto path = dir.file("v1.db");
  loadVersionOne(path);
  ASSERT_EQ(count(path, "PRAGMA user_version"), 1);
  const char* tables[] = {"sessions",      "sequences",       "positions", "samples",         "health_frames",
                          "link_counters", "clock_estimates", "events",    "analysis_results"};
  std::map<std::string, std::int64_t> before;
  for (const char* t : tables) before[t] = count(path, std::string("SELECT count(*) FROM ") + t);
  ASSERT_EQ(before["sessions"], 2);
  ASSERT_EQ(before["samples"], 24);

  {
    // An archive reader takes a version-1 file as it is, without migrating it.
    auto reader = Store::openReadOnly(path);
    ASSERT_TRUE(reader) << reader.error().describe();
    EXPECT_EQ(reader->schemaVersion(), 1);
    auto sessions = reader->sessions();
    ASSERT_TRUE(sessions) << sessions.error().describe();
    ASSERT_EQ(sessions->size(), 2u);
    EXPECT_EQ((*sessions)[1].status, SessionStatus::Interrupted);  // stored running, nobody holds it
  }
  ASSERT_EQ(count(path, "PRAGMA user_version"), 1);

  auto store = Store::open(path, OpenMode::OpenExisting);
  ASSERT_TRUE(store) << store.error().describe();
  EXPECT_EQ(count(path, "PRAGMA user_version"), kSchemaVersion);
  for (const char* t : tables) {
    EXPECT_EQ(count(path, std::string("SELECT count(*) FROM ") + t), before[t]) << t;
  }
  EXPECT_EQ(*store->integrityCheck(), "ok");
  EXPECT_EQ(count(path, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
  // The children still point at the rebuilt sessions table, and the keys are enforced.
  EXPECT_EQ(
      count(path, "SELECT count(*) FROM pragma_foreign_key_list('sequences') WHERE \"table\" = 'sessions'"),
      1);
  EXPECT_FALSE(store->addSequence({99, 0, "x", "outer", "{}"}));
  auto s1 = store->session(1);
  ASSERT_TRUE(s1);
  EXPECT_EQ(s1->status, SessionStatus::Completed);
  EXPECT_EQ(s1->info.campaignFileName, "small.toml");
  auto summary = store->summary(2);
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->positionsComplete, 4);
  EXPECT_EQ(summary->events, 1);
  // The new status is accepted by the rebuilt CHECK constraint.
  EXPECT_TRUE(store->setSessionStatus(1, SessionStatus::Interrupted, "test"));
  EXPECT_EQ(store->session(1)->status, SessionStatus::Interrupted);
}

TEST(StoreMigration, AVersionTwoFileWithDataIsUpgradedToThreeKeepingEveryRowAndTheOldResults) {
  TempDir dir;
  const auto path = dir.file("v2.db");
  loadFixture(path, "store-v2.sql");
  ASSERT_EQ(count(path, "PRAGMA user_version"), 2);
  const char* tables[] = {"sessions",         "sequences",     "positions",       "samples",
                          "health_frames",    "link_counters", "clock_estimates", "events",
                          "analysis_results", "session_leases"};
  std::map<std::string, std::int64_t> before;
  for (const char* t : tables) before[t] = count(path, std::string("SELECT count(*) FROM ") + t);
  ASSERT_EQ(before["samples"], 24);
  ASSERT_EQ(before["analysis_results"], 1);

  {
    // Read-only: the v2 file as it is; it has no runs, and says so by an empty list.
    auto reader = Store::openReadOnly(path);
    ASSERT_TRUE(reader) << reader.error().describe();
    EXPECT_EQ(reader->schemaVersion(), 2);
    auto runs = reader->analysisRuns(1);
    ASSERT_TRUE(runs) << runs.error().describe();
    EXPECT_TRUE(runs->empty());
    EXPECT_EQ(reader->summary(1)->analysisRuns, 0);
    EXPECT_EQ(reader->analysisRunPoints(1).error().code, Errc::NotFound);
    EXPECT_EQ(reader->analysisResults(1)->size(), 1u);
    // Its CSV export has the tables it has.
    auto files = exportCsv(*reader, 1, dir.file("csv"));
    ASSERT_TRUE(files) << files.error().describe();
    EXPECT_EQ(files->size(), 10u);
  }
  ASSERT_EQ(count(path, "PRAGMA user_version"), 2);

  auto store = Store::open(path, OpenMode::OpenExisting);
  ASSERT_TRUE(store) << store.error().describe();
  EXPECT_EQ(count(path, "PRAGMA user_version"), kSchemaVersion);
  for (const char* t : tables) {
    EXPECT_EQ(count(path, std::string("SELECT count(*) FROM ") + t), before[t]) << t;
  }
  EXPECT_EQ(*store->integrityCheck(), "ok");
  EXPECT_EQ(count(path, "SELECT count(*) FROM pragma_foreign_key_check"), 0);
  EXPECT_EQ(store->session(2)->status, SessionStatus::Interrupted);
  EXPECT_EQ(store->session(2)->statusReason, "stopped by a signal (SIGTERM)");

  // The old results still read and write beside the new runs.
  auto old = store->analysisResults(1);
  ASSERT_TRUE(old);
  ASSERT_EQ(old->size(), 1u);
  EXPECT_EQ((*old)[0].kind, "scurve");
  EXPECT_EQ((*old)[0].resultJson, R"({"amplitude_px":0.01})");
  EXPECT_TRUE(store->addAnalysisResult(1, std::nullopt, "summary", "{}"));
  const SequenceId sequence = (*store->sequences(1))[0].sequence.id;
  const ScurvePointRow point{sequence, 2, 0.0008, 511.54, 0.54, 511.55, 0.01, 0.009, 0.001, std::nullopt};
  auto run = store->addAnalysisRun(1, AnalysisRunRecord{0, 0, "", "test", "{}", R"({"schema":1})", 1, ""},
                                   std::span(&point, 1), {});
  ASSERT_TRUE(run) << run.error().describe();
  EXPECT_EQ(store->analysisRunPoints(*run)->scurve, std::vector<ScurvePointRow>{point});
  EXPECT_EQ(store->summary(1)->analysisRuns, 1);
  EXPECT_EQ(store->summary(1)->analysisResults, 2);
  // The new tables' keys are enforced.
  EXPECT_EQ(count(path, "SELECT count(*) FROM pragma_foreign_key_list('analysis_scurve_points')"), 2);
}

TEST(StoreMigration, AVersionThreeFileIsUpgradedToFourGivingEverySessionItsOwnUuidInPlace) {
  TempDir dir;
  const auto path = dir.file("v3.db");
  loadFixture(path, "store-v3.sql");
  ASSERT_EQ(count(path, "PRAGMA user_version"), 3);
  const char* tables[] = {"sessions",
                          "sequences",
                          "positions",
                          "samples",
                          "events",
                          "analysis_runs",
                          "session_leases",
                          "analysis_results",
                          "link_counters",
                          "clock_estimates",
                          "analysis_scurve_points"};
  std::map<std::string, std::int64_t> before;
  for (const char* t : tables) before[t] = count(path, std::string("SELECT count(*) FROM ") + t);
  ASSERT_EQ(before["analysis_runs"], 1);
  {
    // Read-only: as it is, without identities.
    auto reader = Store::openReadOnly(path);
    ASSERT_TRUE(reader) << reader.error().describe();
    EXPECT_EQ(reader->session(1)->uuid, "");
  }
  std::string uuids[2];
  {
    auto store = Store::open(path, OpenMode::OpenExisting);
    ASSERT_TRUE(store) << store.error().describe();
    EXPECT_EQ(count(path, "PRAGMA user_version"), kSchemaVersion);
    for (const char* t : tables) {
      EXPECT_EQ(count(path, std::string("SELECT count(*) FROM ") + t), before[t]) << t;
    }
    EXPECT_EQ(*store->integrityCheck(), "ok");
    for (SessionId id : {1, 2}) {
      auto s = store->session(id);
      ASSERT_TRUE(s);
      EXPECT_TRUE(isUuid(s->uuid)) << s->uuid;
      EXPECT_EQ(s->uuid[14], '4');
      EXPECT_NE(std::string("89ab").find(s->uuid[19]), std::string::npos) << s->uuid;
      EXPECT_EQ(s->info.benchName, "");  // unknown for a session recorded before version 4
      uuids[id - 1] = s->uuid;
    }
    EXPECT_NE(uuids[0], uuids[1]);
    EXPECT_EQ(store->analysisRuns(1)->size(), 1u);
    // A new session gets its own identity and this host.
    SessionInfo info = exampleSession();
    info.benchName = "lab-2";
    auto created = store->createSession(info);
    ASSERT_TRUE(created);
    auto s = store->session(*created);
    EXPECT_TRUE(isUuid(s->uuid));
    EXPECT_NE(s->uuid, uuids[0]);
    EXPECT_EQ(s->info.benchName, "lab-2");
    EXPECT_FALSE(s->info.host.empty());
  }
  // Opened again: the identities stay what the upgrade gave them.
  auto again = Store::open(path, OpenMode::OpenExisting);
  ASSERT_TRUE(again);
  EXPECT_EQ(again->session(1)->uuid, uuids[0]);
  EXPECT_EQ(again->session(2)->uuid, uuids[1]);
  // The identity is unique in the file.
  EXPECT_EQ(count(path, "SELECT count(DISTINCT uuid) FROM sessions"), 3);
}

TEST(StoreUuid, NewOnesAreVersionFourAndDistinct) {
  std::set<std::string> seen;
  for (int i = 0; i < 1000; ++i) {
    const std::string u = newUuid();
    ASSERT_TRUE(isUuid(u)) << u;
    ASSERT_EQ(u[14], '4');
    seen.insert(u);
  }
  EXPECT_EQ(seen.size(), 1000u);
  EXPECT_FALSE(isUuid("0F8FAD5B-D9CB-469F-A165-70867728950E"));  // uppercase is not the stored form
  EXPECT_FALSE(isUuid("0f8fad5b-d9cb-469f-a165-70867728950"));
  EXPECT_FALSE(isUuid("0f8fad5bxd9cb-469f-a165-70867728950e"));
}

TEST(StoreMigration, SeveralProcessesMigratingAVersionOneFileAtOnceAllSucceed) {
  TempDir dir;
  const auto path = dir.file("v1.db");
  loadVersionOne(path);
  int gate[2];
  ASSERT_EQ(pipe(gate), 0);
  std::vector<pid_t> children;
  for (int i = 0; i < 4; ++i) {
    const pid_t child = fork();
    if (child == 0) {
      close(gate[1]);
      char c = 0;
      (void)!read(gate[0], &c, 1);  // all start when the gate closes
      auto store = Store::open(path, OpenMode::OpenExisting);
      if (!store) {
        fprintf(stderr, "%s\n", store.error().message.c_str());
        _exit(1);
      }
      _exit(store->sessions() ? 0 : 2);
    }
    children.push_back(child);
  }
  close(gate[0]);
  close(gate[1]);
  for (pid_t child : children) {
    int status = 0;
    waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child " << child;
  }
  EXPECT_EQ(count(path, "PRAGMA user_version"), kSchemaVersion);
  EXPECT_EQ(count(path, "SELECT count(*) FROM samples"), 24);
}

TEST(StoreConcurrency, SeveralProcessesCreatingANewStoreAtOnceAllSucceed) {
  TempDir dir;
  const auto path = dir.file("new.db");
  int gate[2];
  ASSERT_EQ(pipe(gate), 0);
  constexpr int kWriters = 6;
  std::vector<pid_t> children;
  for (int i = 0; i < kWriters; ++i) {
    const pid_t child = fork();
    if (child == 0) {
      close(gate[1]);
      char c = 0;
      (void)!read(gate[0], &c, 1);
      auto store = Store::open(path);
      if (!store) {
        fprintf(stderr, "open: %s\n", store.error().message.c_str());
        _exit(1);
      }
      auto session = store->createSession(exampleSession());
      if (!session) {
        fprintf(stderr, "create: %s\n", session.error().message.c_str());
        _exit(2);
      }
      _exit(0);
    }
    children.push_back(child);
  }
  close(gate[0]);
  close(gate[1]);
  for (pid_t child : children) {
    int status = 0;
    waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child " << child;
  }
  EXPECT_EQ(count(path, "SELECT count(*) FROM sessions"), kWriters);
  EXPECT_EQ(count(path, "PRAGMA user_version"), kSchemaVersion);
}

TEST(StoreLease, ASecondWriterIsRefusedNamingTheHolderAndADeadHoldersLeaseIsTakenOver) {
  TempDir dir;
  const auto path = dir.file("lease.db");
  SessionId session = 0;
  {
    auto store = Store::open(path);
    ASSERT_TRUE(store);
    session = *store->createSession(exampleSession());
    ASSERT_TRUE(store->setSessionStatus(session, SessionStatus::Paused, "test"));
    ASSERT_TRUE(store->releaseSession(session));
  }
  const Holder holder = holdLease(path, session);
  ASSERT_GT(holder.pid, 0) << "the holding child failed";

  auto store = Store::open(path, OpenMode::OpenExisting);
  ASSERT_TRUE(store);
  auto refused = store->claimSession(session);
  ASSERT_FALSE(refused);
  const std::string expected =
      "session 1 is being written by PID " + std::to_string(holder.pid) + " on host ";
  EXPECT_NE(refused.error().message.find(expected), std::string::npos) << refused.error().message;
  EXPECT_NE(refused.error().message.find(" since 20"), std::string::npos) << refused.error().message;
  // The writer itself checks the lease as well.
  auto writer = SessionWriter::open(path, session);
  ASSERT_FALSE(writer);
  EXPECT_NE(writer.error().message.find(expected), std::string::npos) << writer.error().message;
  // A reader sees who writes it; the session is running while its writer lives.
  auto live = store->session(session);
  ASSERT_TRUE(live && live->lease);
  EXPECT_EQ(live->lease->pid, holder.pid);
  EXPECT_EQ(live->status, SessionStatus::Running);

  // The holder dies without giving the lease back.
  ASSERT_EQ(write(holder.release, "x", 1), 1);
  close(holder.release);
  int status = 0;
  ASSERT_EQ(waitpid(holder.pid, &status, 0), holder.pid);
  auto dead = store->session(session);
  ASSERT_TRUE(dead);
  EXPECT_EQ(dead->status, SessionStatus::Interrupted);
  EXPECT_TRUE(dead->writerGone);
  EXPECT_NE(dead->statusReason.find("PID " + std::to_string(holder.pid)), std::string::npos)
      << dead->statusReason;

  auto claim = store->claimSession(session);
  ASSERT_TRUE(claim) << claim.error().describe();
  EXPECT_TRUE(claim->tookOver);
  EXPECT_TRUE(hasEvent(*store, session, "lease_takeover"));
  EXPECT_EQ(count(path, "SELECT count(*) FROM sessions WHERE status = 'interrupted'"), 1);  // stored so
  EXPECT_TRUE(SessionWriter::open(path, session)) << "the new holder may write";
  // Claiming again from the holder is fine and adds nothing.
  auto again = store->claimSession(session);
  ASSERT_TRUE(again);
  EXPECT_FALSE(again->tookOver);
  EXPECT_EQ(count(path, "SELECT count(*) FROM events WHERE kind = 'lease_takeover'"), 1);
}

TEST(StoreLease, AKilledWritersFilesAreListedByTheNextReaderAndRecoveredByTheNextWriter) {
  TempDir dir;
  const auto path = dir.file("killed.db");
  const int code = inChild([&] {
    auto store = Store::open(path);
    if (!store) return 1;
    auto session = store->createSession(exampleSession());
    if (!session) return 2;
    auto sequence = store->addSequence({*session, 0, "scurve_outer", "outer", "{}"});
    if (!sequence) return 3;
    auto writer = SessionWriter::open(path, *session);
    if (!writer) return 4;
    for (int ordinal = 0; ordinal < 3; ++ordinal) {
      if (!(*writer)->writePosition(patternBatch(*sequence, ordinal, 5))) return 5;
    }
    if (!(*writer)->flush()) return 6;
    raise(SIGKILL);  // mid-run, holding the lease, the WAL not checkpointed
    return 7;
  });
  ASSERT_EQ(code, -SIGKILL);
  EXPECT_TRUE(std::filesystem::exists(path.string() + "-wal"));
  EXPECT_TRUE(std::filesystem::exists(path.string() + "-shm"));

  // The next reader, in a directory it cannot write: the commits in the WAL are there.
  std::filesystem::permissions(dir.path(), std::filesystem::perms(0555));
  const int read = inChild(
      [&] {
        auto store = Store::openReadOnly(path);
        if (!store) {
          fprintf(stderr, "%s\n", store.error().message.c_str());
          return 1;
        }
        auto summary = store->summary(1);
        if (!summary) return 2;
        if (summary->session.status != SessionStatus::Interrupted) return 3;
        return summary->positionsComplete == 3 ? 0 : 4;
      },
      true);
  std::filesystem::permissions(dir.path(), std::filesystem::perms(0700));
  EXPECT_EQ(read, 0);

  auto store = Store::open(path, OpenMode::OpenExisting);
  ASSERT_TRUE(store) << store.error().describe();
  ASSERT_TRUE(store->claimSession(1));
  EXPECT_EQ(*store->integrityCheck(), "ok");
  EXPECT_EQ(store->summary(1)->positionsComplete, 3);
  EXPECT_TRUE(hasEvent(*store, 1, "lease_takeover"));
}

TEST(StoreArchive, AStoreInAReadOnlyDirectoryIsReadAndWritersSayWhyNot) {
  TempDir dir;
  const auto path = dir.file("archive.db");
  {
    auto store = Store::open(path);
    ASSERT_TRUE(store);
    const SessionId session = *store->createSession(exampleSession());
    ASSERT_TRUE(store->setSessionStatus(session, SessionStatus::Completed, ""));
    ASSERT_TRUE(store->releaseSession(session));
  }  // closed: no -wal or -shm left
  ASSERT_FALSE(std::filesystem::exists(path.string() + "-shm"));
  std::filesystem::permissions(path, std::filesystem::perms(0444));
  std::filesystem::permissions(dir.path(), std::filesystem::perms(0555));
  const int code = inChild(
      [&] {
        auto reader = Store::openReadOnly(path);
        if (!reader) {
          fprintf(stderr, "reader: %s\n", reader.error().message.c_str());
          return 1;
        }
        auto sessions = reader->sessions();
        if (!sessions || sessions->size() != 1 || sessions->front().status != SessionStatus::Completed)
          return 2;
        if (!reader->summary(1)) return 3;
        auto writer = Store::open(path, OpenMode::OpenExisting);
        if (writer) return 4;
        const std::string& m = writer.error().message;
        if (m.find("cannot write " + path.string() + ": directory") == std::string::npos ||
            m.find("is read-only") == std::string::npos) {
          fprintf(stderr, "writer: %s\n", m.c_str());
          return 5;
        }
        return writer.error().code == Errc::Permission ? 0 : 6;
      },
      true);
  std::filesystem::permissions(dir.path(), std::filesystem::perms(0700));
  EXPECT_EQ(code, 0);
  EXPECT_FALSE(std::filesystem::exists(path.string() + "-shm")) << "the reader left files behind";
}

TEST(StoreArchive, AReadOnlyDirectoryWithUncheckpointedCommitsIsRefusedNotReadShort) {
  TempDir dir;
  const auto path = dir.file("short.db");
  ASSERT_EQ(inChild([&] {
              auto store = Store::open(path);
              if (!store || !store->createSession(exampleSession())) return 1;
              raise(SIGKILL);
              return 2;
            }),
            -SIGKILL);
  // Only the -wal survives (copied without its -shm): reading the main file alone would miss the session.
  std::filesystem::remove(path.string() + "-shm");
  ASSERT_GT(std::filesystem::file_size(path.string() + "-wal"), 0u);
  std::filesystem::permissions(dir.path(), std::filesystem::perms(0555));
  const int code = inChild(
      [&] {
        auto reader = Store::openReadOnly(path);
        if (reader) return 1;
        return reader.error().message.find("holds commits not yet in the store") != std::string::npos ? 0 : 2;
      },
      true);
  std::filesystem::permissions(dir.path(), std::filesystem::perms(0700));
  EXPECT_EQ(code, 0);
}

TEST(StoreSessionIds, AMissingSessionIsNamedWithTheSessionsThereAre) {
  TempDir dir;
  const auto path = dir.file("ids.db");
  auto store = Store::open(path);
  ASSERT_TRUE(store);
  auto none = store->session(1);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::NotFound);
  EXPECT_EQ(none.error().message, "no session 1: " + path.string() + " has no sessions");
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(store->createSession(exampleSession()));
  for (const SessionId id : {SessionId{0}, SessionId{-3}, SessionId{99}}) {
    auto missing = store->summary(id);
    ASSERT_FALSE(missing);
    EXPECT_EQ(missing.error().message,
              "no session " + std::to_string(id) + " in " + path.string() + "; sessions are 1..5");
  }
  EXPECT_TRUE(store->checkSession(3));
}

}  // namespace
}  // namespace sb::db
