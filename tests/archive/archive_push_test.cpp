// The archive against a real PostgreSQL server (archive_test_support.h): init, push, push again
// (nothing changes), a session pushed while it grows, a failed position measured again, REAL values
// bit for bit, conflicting copies refused, a push killed with -9 then completed, pushes at once,
// bad URLs and an unreachable server, and the archive read back as the file reads.

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include "archive_test_support.h"
#include "db/archive.h"
#include "db/db_test_support.h"
#include "db/replay.h"
#include "db/session_writer.h"
#include "db/store.h"

namespace sb::db {
namespace {

using sb::testing::ArchiveDatabase;
using sb::testing::pgValue;
using testing::exampleSession;
using testing::patternBatch;
using testing::TempDir;

// A session with `positions` positions of `samples` samples in one sequence, an event and the
// session's own records; returns its id.
SessionId writeSession(const std::filesystem::path& path, int positions, int samples, int firstOrdinal = 0,
                       SessionId existing = 0) {
  auto store = Store::open(path);
  EXPECT_TRUE(store) << store.error().describe();
  SessionId session = existing;
  SequenceId sequence = 0;
  if (existing == 0) {
    SessionInfo info = exampleSession();
    info.benchName = "lab-1";
    session = *store->createSession(info);
    sequence = *store->addSequence({session, 0, "scurve_outer", "outer", R"({"step_deg":0.0004})"});
  } else {
    sequence = (*store->sequences(session))[0].sequence.id;
  }
  auto writer = SessionWriter::open(path, session);
  EXPECT_TRUE(writer) << writer.error().describe();
  for (int p = firstOrdinal; p < firstOrdinal + positions; ++p) {
    PositionBatch batch = patternBatch(sequence, p, samples);
    batch.events.push_back(EventRecord{batch.position.startedHostNs, Severity::Info, "note", "runner",
                                       "position " + std::to_string(p), EventAction::None});
    batch.health.push_back(HealthRecord{batch.position.startedHostNs, 5, 2150, 0, 0});
    batch.clockEstimates.push_back(
        ClockEstimateRecord{batch.position.startedHostNs, 12.5, 0.1, 10, 1.5, true});
    batch.linkCounters.push_back(LinkCountersRecord{});
    batch.windows.push_back(WindowRecord{1, 0, 500, 500, 2, 2, {1, 2, 3, 65535}});
    EXPECT_TRUE((*writer)->writePosition(std::move(batch)));
  }
  EXPECT_TRUE((*writer)->close());
  return session;
}

std::int64_t archived(const std::string& url, const std::string& table) {
  return std::stoll(pgValue(url, "SELECT count(*) FROM starbench." + table));
}

// Every archived row of every table, as one checksum: equal before and after means nothing changed.
std::string archiveChecksum(const std::string& url) {
  std::string all;
  for (const char* table : {"sessions", "sequences", "positions", "samples", "raw_windows", "health_frames",
                            "link_counters", "clock_estimates", "events", "analysis_results", "analysis_runs",
                            "analysis_scurve_points", "analysis_grid_points"}) {
    all +=
        pgValue(url, std::string("SELECT md5(coalesce(string_agg(t::text, '|' ORDER BY t::text), '')) FROM "
                                 "starbench.") +
                         table + " t");
  }
  return all;
}

void execFile(const std::filesystem::path& path, const std::string& sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &message);
  const std::string text = message != nullptr ? message : "";
  sqlite3_free(message);
  sqlite3_close(db);
  ASSERT_EQ(rc, SQLITE_OK) << text;
}

TEST(ArchiveInit, CreatesTheSchemaOnceAndThenHasNothingToDo) {
  ArchiveDatabase db;
  auto first = archive::init(db.url());
  ASSERT_TRUE(first) << first.error().describe();
  EXPECT_EQ(first->fromVersion, 0);
  EXPECT_EQ(first->toVersion, archive::kArchiveSchemaVersion);
  auto second = archive::init(db.url());
  ASSERT_TRUE(second) << second.error().describe();
  EXPECT_EQ(second->fromVersion, archive::kArchiveSchemaVersion);
  EXPECT_EQ(pgValue(db.url(), "SELECT version FROM starbench.schema_version"),
            std::to_string(archive::kArchiveSchemaVersion));
}

TEST(ArchiveInit, ANewerServerSchemaIsRefused) {
  ArchiveDatabase db;
  ASSERT_TRUE(archive::init(db.url()));
  pgValue(db.url(), "UPDATE starbench.schema_version SET version = 99");
  auto refused = archive::init(db.url());
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("newer than this program"), std::string::npos)
      << refused.error().message;
}

TEST(ArchivePush, CopiesEveryTableAndASecondPushChangesNothing) {
  ArchiveDatabase db;
  ASSERT_TRUE(archive::init(db.url()));
  TempDir dir;
  const auto file = dir.file("bench.sqlite");
  const SessionId session = writeSession(file, 4, 25);
  {
    auto store = Store::open(file);
    ASSERT_TRUE(store->addAnalysisResult(session, std::nullopt, "summary", R"({"a":1})"));
    const SequenceId sequence = (*store->sequences(session))[0].sequence.id;
    const ScurvePointRow point{sequence, 2, 0.0008, 511.54, 0.54, 511.55, 0.01, 0.009, 0.001, std::nullopt};
    ASSERT_TRUE(store->addAnalysisRun(session,
                                      AnalysisRunRecord{0, 0, "", "test", "{}", R"({"schema":1})", 1, ""},
                                      std::span(&point, 1), {}));
    ASSERT_TRUE(store->setSessionStatus(session, SessionStatus::Completed, ""));
  }
  auto pushed = archive::push(file, {}, db.url());
  ASSERT_TRUE(pushed) << pushed.error().describe();
  ASSERT_EQ(pushed->size(), 1u);
  EXPECT_EQ((*pushed)[0].positionsAdded, 4);
  EXPECT_EQ((*pushed)[0].samplesAdded, 100);
  EXPECT_EQ(archived(db.url(), "sessions"), 1);
  EXPECT_EQ(archived(db.url(), "sequences"), 1);
  EXPECT_EQ(archived(db.url(), "positions"), 4);
  EXPECT_EQ(archived(db.url(), "samples"), 100);
  EXPECT_EQ(archived(db.url(), "raw_windows"), 4);
  EXPECT_EQ(archived(db.url(), "health_frames"), 4);
  EXPECT_EQ(archived(db.url(), "link_counters"), 4);
  EXPECT_EQ(archived(db.url(), "clock_estimates"), 4);
  EXPECT_EQ(archived(db.url(), "events"), 4);
  EXPECT_EQ(archived(db.url(), "analysis_results"), 1);
  EXPECT_EQ(archived(db.url(), "analysis_runs"), 1);
  EXPECT_EQ(archived(db.url(), "analysis_scurve_points"), 1);
  EXPECT_EQ(pgValue(db.url(), "SELECT status || ' ' || bench_name FROM starbench.sessions"),
            "completed lab-1");
  EXPECT_EQ(pgValue(db.url(), "SELECT encode(pixels_u16le, 'hex') FROM starbench.raw_windows LIMIT 1"),
            "010002000300ffff");  // u16 little endian
  EXPECT_EQ(pgValue(db.url(), "SELECT uuid::text FROM starbench.sessions"),
            Store::open(file)->session(session)->uuid);

  const std::string before = archiveChecksum(db.url());
  auto again = archive::push(file, {session}, db.url());
  ASSERT_TRUE(again) << again.error().describe();
  EXPECT_EQ((*again)[0].rowsAdded, 0);
  EXPECT_FALSE((*again)[0].statusAdvanced);
  EXPECT_EQ(archiveChecksum(db.url()), before);
}

TEST(ArchivePush, RealValuesArriveBitForBit) {
  ArchiveDatabase db;
  ASSERT_TRUE(archive::init(db.url()));
  TempDir dir;
  const auto file = dir.file("bench.sqlite");
  const SessionId session = writeSession(file, 1, 8);
  // Values 15 digits would round: neighbours of 1, a sum that is not its decimal, the smallest
  // normal and a subnormal, huge and tiny magnitudes.
  const double values[] = {std::nextafter(1.0, 2.0),
                           0.1 + 0.2,
                           std::numeric_limits<double>::min(),
                           std::numeric_limits<double>::denorm_min() * 3,
                           1.0e300 / 3.0,
                           -2.0 / 3.0,
                           511.49999999999994,
                           std::nextafter(511.5, 0.0)};
  for (int i = 0; i < 8; ++i) {
    sqlite3* handle = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &handle), SQLITE_OK);
    sqlite3_stmt* st = nullptr;
    sqlite3_prepare_v2(handle, "UPDATE samples SET x_px = ?1, y_px = ?2 WHERE sample_index = ?3", -1, &st,
                       nullptr);
    sqlite3_bind_double(st, 1, values[i]);
    sqlite3_bind_double(st, 2, -values[i]);
    sqlite3_bind_int(st, 3, i);
    ASSERT_EQ(sqlite3_step(st), SQLITE_DONE);
    sqlite3_finalize(st);
    sqlite3_close(handle);
  }
  auto pushed = archive::push(file, {session}, db.url());
  ASSERT_TRUE(pushed) << pushed.error().describe();
  for (int i = 0; i < 8; ++i) {
    const std::string bits = pgValue(
        db.url(),
        "SELECT encode(float8send(x_px), 'hex') || encode(float8send(y_px), 'hex') FROM starbench.samples "
        "WHERE sample_index = " +
            std::to_string(i));
    const std::string expected = fmt::format("{:016x}{:016x}", std::bit_cast<std::uint64_t>(values[i]),
                                             std::bit_cast<std::uint64_t>(-values[i]));
    EXPECT_EQ(bits, expected) << "sample " << i;
  }
  // And back: the archive's reader gives the file's statistics, bit for bit.
  auto reader = archive::openReader(db.url());
  ASSERT_TRUE(reader) << reader.error().describe();
  auto store = Store::openReadOnly(file);
  std::vector<ReplaySequence> fromFile;
  std::vector<ReplaySequence> fromArchive;
  ASSERT_TRUE(forEachReplaySequence(*store, session, [&](ReplaySequence&& s) -> Status {
    fromFile.push_back(std::move(s));
    return {};
  }));
  ASSERT_TRUE(forEachReplaySequence(**reader, 1, [&](ReplaySequence&& s) -> Status {
    fromArchive.push_back(std::move(s));
    return {};
  }));
  ASSERT_EQ(fromFile.size(), fromArchive.size());
  ASSERT_EQ(fromFile[0].points.size(), fromArchive[0].points.size());
  for (std::size_t i = 0; i < fromFile[0].points.size(); ++i) {
    const auto& a = fromFile[0].points[i];
    const auto& b = fromArchive[0].points[i];
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.stats.meanXPx), std::bit_cast<std::uint64_t>(b.stats.meanXPx));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.stats.stdYPx), std::bit_cast<std::uint64_t>(b.stats.stdYPx));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.commandedOuterDeg),
              std::bit_cast<std::uint64_t>(b.commandedOuterDeg));
    EXPECT_EQ(a.stats.count, b.stats.count);
  }
  auto summary = (*reader)->summary(1);
  ASSERT_TRUE(summary) << summary.error().describe();
  EXPECT_EQ(summary->samples, 8);
  EXPECT_EQ(summary->session.uuid, store->session(session)->uuid);
  EXPECT_EQ(summary->session.info.campaignText, exampleSession().campaignText);
}

TEST(ArchivePush, ASessionStillBeingWrittenIsPushedSoFarAndFinishedLater) {
  ArchiveDatabase db;
  ASSERT_TRUE(archive::init(db.url()));
  TempDir dir;
  const auto file = dir.file("bench.sqlite");
  const SessionId session = writeSession(file, 2, 10);
  auto first = archive::push(file, {session}, db.url());
  ASSERT_TRUE(first) << first.error().describe();
  EXPECT_EQ(pgValue(db.url(), "SELECT status FROM starbench.sessions"), "running");
  EXPECT_EQ(archived(db.url(), "positions"), 2);

  // Two more positions, a failed one among them, then the failed one measured again.
  writeSession(file, 2, 10, 2, session);
  execFile(file, "UPDATE positions SET status = 'failed' WHERE ordinal = 3");
  auto second = archive::push(file, {session}, db.url());
  ASSERT_TRUE(second) << second.error().describe();
  EXPECT_EQ((*second)[0].positionsAdded, 2);
  EXPECT_EQ((*second)[0].samplesAdded, 20);
  EXPECT_EQ(archived(db.url(), "events"), 4);
  execFile(file, "UPDATE positions SET status = 'complete', attempts = 2 WHERE ordinal = 3");
  {
    auto store = Store::open(file);
    ASSERT_TRUE(store->setSessionStatus(session, SessionStatus::Completed, ""));
  }
  auto third = archive::push(file, {session}, db.url());
  ASSERT_TRUE(third) << third.error().describe();
  EXPECT_EQ((*third)[0].positionsAdded, 1);  // the failed one, replaced with its samples
  EXPECT_EQ((*third)[0].samplesAdded, 10);
  EXPECT_TRUE((*third)[0].statusAdvanced);
  EXPECT_EQ(archived(db.url(), "positions"), 4);
  EXPECT_EQ(archived(db.url(), "samples"), 40);
  EXPECT_EQ(pgValue(db.url(), "SELECT attempts FROM starbench.positions WHERE ordinal = 3"), "2");
  EXPECT_EQ(pgValue(db.url(), "SELECT status FROM starbench.sessions"), "completed");
}

TEST(ArchivePush, AConflictingCopyOfAnArchivedSessionIsRefusedAndNothingChanges) {
  ArchiveDatabase db;
  ASSERT_TRUE(archive::init(db.url()));
  TempDir dir;
  const auto file = dir.file("bench.sqlite");
  const SessionId session = writeSession(file, 3, 5);
  ASSERT_TRUE(archive::push(file, {session}, db.url()));
  const std::string before = archiveChecksum(db.url());

  struct Case {
    const char* edit;
    const char* says;
  };
  const Case cases[] = {
      {"UPDATE samples SET x_px = x_px + 1; UPDATE positions SET finished_host_ns = finished_host_ns + 1 "
       "WHERE ordinal = 1",
       "position 1 of sequence 0 differs"},
      {"UPDATE sessions SET campaign_text = 'changed'", "campaign_text differs"},
      {"UPDATE sequences SET parameters_json = '{}'", "sequence 0 differs"},
      {"DELETE FROM events WHERE id = 1", "rows of events"},
  };
  for (const Case& c : cases) {
    const auto copy = dir.file("copy.sqlite");
    std::filesystem::remove(copy);
    std::filesystem::copy_file(file, copy);
    execFile(copy, c.edit);
    auto refused = archive::push(copy, {session}, db.url());
    ASSERT_FALSE(refused) << c.edit;
    EXPECT_EQ(refused.error().code, Errc::Storage);
    EXPECT_NE(refused.error().message.find(c.says), std::string::npos) << refused.error().message;
    EXPECT_NE(refused.error().message.find("not overwritten"), std::string::npos) << refused.error().message;
    EXPECT_EQ(archiveChecksum(db.url()), before) << c.edit;
  }
}

TEST(ArchivePush, APushKilledWithSignalNineLeavesNothingAndTheNextCompletesIt) {
  ArchiveDatabase db;
  ASSERT_TRUE(archive::init(db.url()));
  TempDir dir;
  const auto file = dir.file("bench.sqlite");
  const SessionId session = writeSession(file, 40, 5000);
  const pid_t child = fork();
  if (child == 0) {
    auto pushed = archive::push(file, {session}, db.url());
    _exit(pushed ? 0 : 1);
  }
  // Killed while its COPY of the samples runs (as the server sees it), or, on a fast machine that
  // finished first, after: the next push must give the same archive either way.
  bool seen = false;
  for (int i = 0; i < 4000 && !seen; ++i) {
    seen = pgValue(db.url(),
                   "SELECT count(*) FROM pg_stat_activity WHERE query LIKE 'COPY starbench.samples%' AND "
                   "datname = current_database()") != "0";
    if (!seen) std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  kill(child, SIGKILL);
  int status = 0;
  waitpid(child, &status, 0);
  EXPECT_TRUE(seen);
  // The server notices the dead client and rolls its transaction back.
  for (int i = 0; i < 5000; ++i) {
    if (pgValue(db.url(),
                "SELECT count(*) FROM pg_stat_activity WHERE datname = current_database() AND pid <> "
                "pg_backend_pid()") == "0")
      break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (WIFSIGNALED(status)) {
    EXPECT_EQ(archived(db.url(), "samples"), 0);
  }
  auto again = archive::push(file, {session}, db.url());
  ASSERT_TRUE(again) << again.error().describe();
  EXPECT_EQ(archived(db.url(), "positions"), 40);
  EXPECT_EQ(archived(db.url(), "samples"), 200000);
  EXPECT_EQ(archived(db.url(), "events"), 40);
}

TEST(ArchivePush, TwoBenchesPushingAtOnceAndTheSameSessionTwiceAtOnceBothEndWhole) {
  ArchiveDatabase db;
  ASSERT_TRUE(archive::init(db.url()));
  TempDir dir;
  const auto a = dir.file("bench-a.sqlite");
  const auto b = dir.file("bench-b.sqlite");
  writeSession(a, 5, 200);
  writeSession(b, 6, 200);
  // Bench a twice (the same session at once), bench b once.
  std::vector<pid_t> children;
  for (const auto* path : {&a, &a, &b}) {
    const pid_t child = fork();
    if (child == 0) _exit(archive::push(*path, {}, db.url()) ? 0 : 1);
    children.push_back(child);
  }
  for (const pid_t child : children) {
    int status = 0;
    waitpid(child, &status, 0);
    EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  }
  EXPECT_EQ(archived(db.url(), "sessions"), 2);  // both benches' session 1, told apart by UUID
  EXPECT_EQ(archived(db.url(), "positions"), 11);
  EXPECT_EQ(archived(db.url(), "samples"), 2200);
  EXPECT_EQ(pgValue(db.url(), "SELECT string_agg(id::text, ',' ORDER BY id) FROM starbench.sessions"), "1,2");
}

TEST(ArchivePush, AnUnreachableServerOrAMissingSchemaIsOneClearErrorAndNoPasswordIsShown) {
  TempDir dir;
  const auto file = dir.file("bench.sqlite");
  writeSession(file, 1, 3);
  auto down = archive::push(file, {}, "postgresql://lab:s3cret@/archive?host=/nonexistent&port=1");
  ASSERT_FALSE(down);
  EXPECT_EQ(down.error().code, Errc::Disconnected);
  EXPECT_EQ(down.error().message.find("s3cret"), std::string::npos) << down.error().message;
  EXPECT_NE(down.error().message.find("postgresql://lab:***@/archive"), std::string::npos)
      << down.error().message;
  EXPECT_NE(down.error().message.find("cannot connect"), std::string::npos) << down.error().message;

  ArchiveDatabase db;
  auto noSchema = archive::push(file, {}, db.url());
  ASSERT_FALSE(noSchema);
  EXPECT_NE(noSchema.error().message.find("archive init"), std::string::npos) << noSchema.error().message;
  auto reader = archive::openReader(db.url());
  ASSERT_FALSE(reader);
  EXPECT_NE(reader.error().message.find("archive init"), std::string::npos) << reader.error().message;

  auto bad = archive::init("postgresql://[not a url");
  ASSERT_FALSE(bad);
}

TEST(ArchiveUrl, PasswordsAreRedactedWhereverTheyAre) {
  EXPECT_EQ(archive::redactUrl("postgresql://u:pw@host:5432/db?sslmode=require"),
            "postgresql://u:***@host:5432/db?sslmode=require");
  EXPECT_EQ(archive::redactUrl("postgresql://host/db?user=u&password=pw&sslmode=require"),
            "postgresql://host/db?user=u&password=***&sslmode=require");
  EXPECT_EQ(archive::redactUrl("host=h password=pw dbname=d"), "host=h password=*** dbname=d");
  EXPECT_EQ(archive::redactUrl("postgresql://u@host/db"), "postgresql://u@host/db");
  EXPECT_EQ(archive::urlPassword("postgresql://u:pw@host/db"), "pw");
  EXPECT_EQ(archive::urlPassword("postgresql://u@host/db"), "");
  EXPECT_TRUE(archive::isArchiveUrl("postgres://h/d"));
  EXPECT_FALSE(archive::isArchiveUrl("bench.sqlite"));
}

}  // namespace
}  // namespace sb::db
