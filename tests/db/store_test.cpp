#include "db/store.h"

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <fstream>
#include <iterator>

#include "db/sha256.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::TempDir;

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

// Runs fixed SQL through the raw C API, to inspect a file the way the sqlite3 shell would.
std::string queryText(const std::filesystem::path& path, const char* sql) {
  sqlite3* db = nullptr;
  sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
  sqlite3_stmt* statement = nullptr;
  std::string text;
  if (sqlite3_prepare_v2(db, sql, -1, &statement, nullptr) == SQLITE_OK &&
      sqlite3_step(statement) == SQLITE_ROW) {
    const unsigned char* value = sqlite3_column_text(statement, 0);
    text = value != nullptr ? reinterpret_cast<const char*>(value) : "";
  }
  sqlite3_finalize(statement);
  sqlite3_close(db);
  return text;
}

void execRaw(const std::filesystem::path& path, const char* sql) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(path.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, &message), SQLITE_OK) << (message ? message : "");
  sqlite3_close(db);
}

TEST(StoreOpen, CreatesVersionedWalFile) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  auto store = Store::open(path);
  ASSERT_TRUE(store) << store.error().describe();
  EXPECT_EQ(queryText(path, "PRAGMA user_version"), std::to_string(kSchemaVersion));
  EXPECT_EQ(queryText(path, "PRAGMA journal_mode"), "wal");
  EXPECT_EQ(*store->integrityCheck(), "ok");
  EXPECT_EQ(queryText(path, "SELECT count(*) FROM sqlite_schema WHERE type = 'table'"),
            "15");  // v1's ten, v2's session_leases, v3's three analysis tables, v5's position_settling
}

TEST(StoreOpen, ReopenKeepsData) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  {
    auto store = Store::open(path);
    ASSERT_TRUE(store);
    ASSERT_TRUE(store->createSession(exampleSession()));
  }
  auto store = Store::open(path, OpenMode::OpenExisting);
  ASSERT_TRUE(store) << store.error().describe();
  auto sessions = store->sessions();
  ASSERT_TRUE(sessions);
  EXPECT_EQ(sessions->size(), 1u);
}

TEST(StoreOpen, RefusesMissingFileWhenItMustExist) {
  TempDir dir;
  const auto path = dir.file("absent.db");
  auto store = Store::open(path, OpenMode::OpenExisting);
  ASSERT_FALSE(store);
  EXPECT_EQ(store.error().code, Errc::NotFound);
  EXPECT_NE(store.error().message.find("absent.db"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path));
  auto readOnly = Store::openReadOnly(path);
  ASSERT_FALSE(readOnly);
  EXPECT_EQ(readOnly.error().code, Errc::NotFound);
}

TEST(StoreOpen, RefusesMissingDirectory) {
  TempDir dir;
  const auto path = dir.file("no/such/dir/bench.db");
  auto store = Store::open(path);
  ASSERT_FALSE(store);
  EXPECT_EQ(store.error().code, Errc::NotFound);
  EXPECT_NE(store.error().message.find("no/such/dir"), std::string::npos) << store.error().message;
}

TEST(StoreOpen, RefusesReadOnlyLocation) {
  // /proc refuses new files even to root, unlike a chmod'ed directory.
  auto store = Store::open("/proc/starbench-test.db");
  ASSERT_FALSE(store);
  EXPECT_EQ(store.error().code, Errc::Permission) << store.error().describe();
  EXPECT_NE(store.error().message.find("/proc/starbench-test.db"), std::string::npos);
}

TEST(StoreOpen, RefusesNonSqliteFileAndLeavesItUntouched) {
  TempDir dir;
  const auto path = dir.file("notes.db");
  const std::string content = "this is a lab notebook, not a database\n" + std::string(5000, 'x');
  { std::ofstream(path, std::ios::binary) << content; }
  auto store = Store::open(path);
  ASSERT_FALSE(store);
  EXPECT_EQ(store.error().code, Errc::Storage);
  EXPECT_NE(store.error().message.find("notes.db"), std::string::npos);
  EXPECT_NE(store.error().message.find("not an SQLite database"), std::string::npos) << store.error().message;
  EXPECT_EQ(readFile(path), content);
  EXPECT_FALSE(Store::openReadOnly(path));
}

TEST(StoreOpen, RefusesForeignSqliteDatabase) {
  TempDir dir;
  const auto path = dir.file("other.db");
  execRaw(path, "CREATE TABLE inventory (item TEXT); INSERT INTO inventory VALUES ('lens');");
  auto store = Store::open(path);
  ASSERT_FALSE(store);
  EXPECT_NE(store.error().message.find("not a starbench store"), std::string::npos) << store.error().message;
  EXPECT_EQ(queryText(path, "SELECT item FROM inventory"), "lens");
  EXPECT_EQ(queryText(path, "PRAGMA user_version"), "0");
}

TEST(StoreOpen, RefusesNewerSchemaVersion) {
  TempDir dir;
  const auto path = dir.file("future.db");
  ASSERT_TRUE(Store::open(path));
  execRaw(path, "PRAGMA user_version = 99");
  auto store = Store::open(path);
  ASSERT_FALSE(store);
  EXPECT_EQ(store.error().code, Errc::Storage);
  EXPECT_NE(store.error().message.find("schema version 99 is newer"), std::string::npos)
      << store.error().message;
  EXPECT_FALSE(Store::openReadOnly(path));
  EXPECT_EQ(queryText(path, "PRAGMA user_version"), "99");
}

TEST(StoreOpen, MigratesAnOlderEmptyFile) {
  TempDir dir;
  const auto path = dir.file("old.db");
  execRaw(path, "PRAGMA user_version = 0");  // an SQLite file at version 0, no tables
  ASSERT_FALSE(Store::openReadOnly(path));   // read-only cannot migrate
  auto store = Store::open(path, OpenMode::OpenExisting);
  ASSERT_TRUE(store) << store.error().describe();
  EXPECT_EQ(queryText(path, "PRAGMA user_version"), std::to_string(kSchemaVersion));
  EXPECT_TRUE(store->createSession(exampleSession()));
}

TEST(StoreOpen, RefusesDirectoryAsFile) {
  TempDir dir;
  auto store = Store::open(dir.path());
  ASSERT_FALSE(store);
  EXPECT_EQ(store.error().code, Errc::InvalidArgument);
}

TEST(StoreSessions, CreateStoresProvenanceAndHashes) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  ASSERT_TRUE(store);
  const SessionInfo info = exampleSession();
  auto first = store->createSession(info);
  auto second = store->createSession(info);
  ASSERT_TRUE(first && second);
  EXPECT_EQ(*first, 1);
  EXPECT_EQ(*second, 2);
  auto record = store->session(*first);
  ASSERT_TRUE(record);
  EXPECT_EQ(record->info.campaignText, info.campaignText);
  EXPECT_EQ(record->campaignSha256, sha256Hex(info.campaignText));
  EXPECT_EQ(record->benchSha256, sha256Hex(info.benchText));
  EXPECT_EQ(record->info.sensor.serial, "SN042");
  EXPECT_DOUBLE_EQ(record->info.sensor.frameRateHz, 10.0);
  EXPECT_EQ(record->info.sensor.exposureUs, 50000);
  EXPECT_EQ(record->info.turntableIdn, info.turntableIdn);
  EXPECT_EQ(record->info.notes, info.notes);
  EXPECT_EQ(record->info.startedUtc, info.startedUtc);
  EXPECT_EQ(record->status, SessionStatus::Running);
  EXPECT_FALSE(record->endedUtc);
}

TEST(StoreSessions, StartTimeDefaultsToNowInIso8601) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  SessionInfo info = exampleSession();
  info.startedUtc.clear();
  auto id = store->createSession(info);
  ASSERT_TRUE(id);
  const std::string started = store->session(*id)->info.startedUtc;
  ASSERT_EQ(started.size(), 24u) << started;
  EXPECT_EQ(started[4], '-');
  EXPECT_EQ(started[10], 'T');
  EXPECT_EQ(started.back(), 'Z');
}

TEST(StoreSessions, StatusTransitionsSetAndClearEndTime) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  auto id = store->createSession(exampleSession());
  ASSERT_TRUE(store->setSessionStatus(*id, SessionStatus::Aborted, "operator pressed stop"));
  auto record = store->session(*id);
  EXPECT_EQ(record->status, SessionStatus::Aborted);
  EXPECT_EQ(record->statusReason, "operator pressed stop");
  EXPECT_TRUE(record->endedUtc);
  ASSERT_TRUE(store->setSessionStatus(*id, SessionStatus::Running, "resumed"));
  record = store->session(*id);
  EXPECT_EQ(record->status, SessionStatus::Running);
  EXPECT_FALSE(record->endedUtc);
  auto missing = store->setSessionStatus(77, SessionStatus::Completed, "");
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::NotFound);
  EXPECT_NE(missing.error().message.find("77"), std::string::npos);
}

TEST(StoreSessions, RefusesNonFiniteFrameRate) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  SessionInfo info = exampleSession();
  info.sensor.frameRateHz = std::nan("");
  auto id = store->createSession(info);
  ASSERT_FALSE(id);
  EXPECT_EQ(id.error().code, Errc::InvalidArgument);
  EXPECT_TRUE(store->sessions()->empty());
}

TEST(StoreSequences, AddAndRefuseBadOnes) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  auto session = store->createSession(exampleSession());
  auto sequence = store->addSequence({*session, 0, "scurve_outer", "outer", R"({"step_deg":0.01})"});
  ASSERT_TRUE(sequence) << sequence.error().describe();

  auto duplicate = store->addSequence({*session, 0, "scurve_outer", "outer", "{}"});
  ASSERT_FALSE(duplicate);
  EXPECT_NE(duplicate.error().message.find("already stored"), std::string::npos);
  auto badAxis = store->addSequence({*session, 1, "x", "sideways", "{}"});
  ASSERT_FALSE(badAxis);
  EXPECT_NE(badAxis.error().message.find("sideways"), std::string::npos);
  auto badJson = store->addSequence({*session, 1, "x", "inner", "{not json"});
  ASSERT_FALSE(badJson);
  EXPECT_NE(badJson.error().message.find("JSON"), std::string::npos);
  auto noSession = store->addSequence({42, 0, "x", "inner", "{}"});
  ASSERT_FALSE(noSession);
  EXPECT_EQ(noSession.error().code, Errc::NotFound);

  auto sequences = store->sequences(*session);
  ASSERT_TRUE(sequences);
  ASSERT_EQ(sequences->size(), 1u);
  EXPECT_EQ((*sequences)[0].sequence.info.parametersJson, R"({"step_deg":0.01})");
}

TEST(StoreAnalysisResults, StoredWithOptionalSequence) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  auto session = store->createSession(exampleSession());
  auto sequence = store->addSequence({*session, 0, "scurve_outer", "outer", "{}"});
  ASSERT_TRUE(store->addAnalysisResult(*session, *sequence, "sine_fit", R"({"amplitude_px":0.062})"));
  ASSERT_TRUE(store->addAnalysisResult(*session, std::nullopt, "summary", R"({"improvement":0.438})"));
  EXPECT_FALSE(store->addAnalysisResult(*session, std::nullopt, "summary", "nan"));
  EXPECT_FALSE(store->addAnalysisResult(*session, 999, "sine_fit", "{}"));
  auto results = store->analysisResults(*session);
  ASSERT_TRUE(results);
  ASSERT_EQ(results->size(), 2u);
  EXPECT_EQ((*results)[0].sequenceId, *sequence);
  EXPECT_EQ((*results)[0].kind, "sine_fit");
  EXPECT_FALSE((*results)[1].sequenceId);
}

TEST(StoreReadOnly, ReadsButRefusesWrites) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  {
    auto store = Store::open(path);
    ASSERT_TRUE(store->createSession(exampleSession()));
  }
  auto store = Store::openReadOnly(path);
  ASSERT_TRUE(store) << store.error().describe();
  EXPECT_TRUE(store->readOnly());
  EXPECT_EQ(store->sessions()->size(), 1u);
  auto created = store->createSession(exampleSession());
  ASSERT_FALSE(created);
  EXPECT_EQ(created.error().code, Errc::Permission);
  EXPECT_NE(created.error().message.find("read-only"), std::string::npos);
  EXPECT_FALSE(store->setSessionStatus(1, SessionStatus::Completed, ""));
  EXPECT_EQ(store->session(1)->status, SessionStatus::Running);
}

TEST(StoreSchema, ReadableColumnNamesWithUnits) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  ASSERT_TRUE(Store::open(path));
  for (const char* sql : {"SELECT commanded_outer_deg, readback_inner_deg, settle_time_ns FROM positions",
                          "SELECT x_px, y_px, host_time_ns, sensor_time_us, exposure_us FROM samples",
                          "SELECT pixels_u16le, width_px FROM raw_windows",
                          "SELECT offset_ns, drift_ppm FROM clock_estimates"}) {
    sqlite3* db = nullptr;
    sqlite3_open_v2(path.c_str(), &db, SQLITE_OPEN_READONLY, nullptr);
    sqlite3_stmt* statement = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, sql, -1, &statement, nullptr), SQLITE_OK) << sql;
    sqlite3_finalize(statement);
    sqlite3_close(db);
  }
}

}  // namespace
}  // namespace sb::db
