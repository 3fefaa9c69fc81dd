// `export SESSION --csv DIR --db postgresql://...`: the CSV files from the archive are the file's,
// byte for byte, REAL values with their bits; a session archived before the server's schema 2
// (no file row ids) is refused until a push from its file fills them, after `archive init`
// upgraded the server in place.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "archive_test_support.h"
#include "bench/program_test_support.h"

namespace sb::testing {
namespace {

using sb::testing::ArchiveDatabase;
using sb::testing::pgValue;

std::string campaignText() {
  return archiveCampaign("export", 4, centerXScurve(0.001, 30) + calibrationGrid3x3());
}

std::string slurp(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::set<std::string> fileNames(const std::filesystem::path& directory) {
  std::set<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(directory))
    names.insert(entry.path().filename().string());
  return names;
}

void expectSameFiles(const std::filesystem::path& fromFile, const std::filesystem::path& fromArchive) {
  ASSERT_EQ(fileNames(fromArchive), fileNames(fromFile));
  EXPECT_EQ(fileNames(fromFile).size(), 13U);
  for (const std::string& name : fileNames(fromFile))
    EXPECT_EQ(slurp(fromArchive / name), slurp(fromFile / name)) << name;
}

// Values whose shortest round-trip text needs 17 digits, or is subnormal.
void plantReals(const std::filesystem::path& store) {
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(store.c_str(), &db), SQLITE_OK);
  char* message = nullptr;
  const int rc = sqlite3_exec(db,
                              "UPDATE samples SET x_px = 0.1 + 0.2, y_px = 4.9406564584124654e-324 WHERE "
                              "sample_index = 0 AND position_id = (SELECT min(position_id) FROM samples)",
                              nullptr, nullptr, &message);
  EXPECT_EQ(rc, SQLITE_OK) << (message ? message : "");
  sqlite3_free(message);
  sqlite3_close(db);
}

// A campaign run, its file changed where the REAL values are hard, the archive created.
void runAndInit(const Workdir& dir, const std::string& url) {
  dir.write("export.toml", campaignText());
  auto run = runProgram(dir, {"run", "export.toml", "--quiet"});
  ASSERT_EQ(run.exitCode, 0) << run.err;
  plantReals(dir.file("starbench.sqlite"));
  auto init = runProgram(dir, {"archive", "init", "--to", url});
  ASSERT_EQ(init.exitCode, 0) << init.err;
}

TEST(ArchiveExport, CsvFilesFromTheArchiveAreTheFilesBytes) {
  ArchiveDatabase db;
  Workdir dir;
  ASSERT_NO_FATAL_FAILURE(runAndInit(dir, db.url()));
  auto push = runProgram(dir, {"archive", "push", "--all", "--to", db.url()});
  ASSERT_EQ(push.exitCode, 0) << push.err;

  auto fromFile = runProgram(dir, {"export", "1", "--csv", "file-csv"});
  ASSERT_EQ(fromFile.exitCode, 0) << fromFile.err;
  auto fromArchive = runProgram(dir, {"export", "1", "--csv", "archive-csv", "--db", db.url()});
  ASSERT_EQ(fromArchive.exitCode, 0) << fromArchive.err;
  expectSameFiles(dir.file("file-csv"), dir.file("archive-csv"));
  const std::string samples = slurp(dir.file("archive-csv") / "samples.csv");
  EXPECT_NE(samples.find(",0.30000000000000004,5e-324,"), std::string::npos) << samples.substr(0, 400);

  auto again = runProgram(dir, {"export", "1", "--csv", "archive-csv", "--db", db.url()});
  EXPECT_NE(again.exitCode, 0);
  EXPECT_NE(again.err.find("is not empty"), std::string::npos) << again.err;
  auto missing = runProgram(dir, {"export", "9", "--csv", "none", "--db", db.url()});
  EXPECT_NE(missing.exitCode, 0);
  EXPECT_NE(missing.err.find("no session 9"), std::string::npos) << missing.err;
}

TEST(ArchiveExport, ASessionArchivedBeforeSchema2IsFilledByItsNextPush) {
  ArchiveDatabase db;
  Workdir dir;
  ASSERT_NO_FATAL_FAILURE(runAndInit(dir, db.url()));
  auto push = runProgram(dir, {"archive", "push", "--all", "--to", db.url()});
  ASSERT_EQ(push.exitCode, 0) << push.err;
  // The server as schema 1 left it: migration 2 undone, the pushed rows kept.
  pgValue(
      db.url(),
      "ALTER TABLE starbench.sequences DROP COLUMN source_id; ALTER TABLE starbench.positions DROP COLUMN "
      "source_id; UPDATE starbench.schema_version SET version = 1");

  auto refused = runProgram(dir, {"export", "1", "--csv", "early", "--db", db.url()});
  EXPECT_NE(refused.exitCode, 0);
  EXPECT_NE(refused.err.find("archive init"), std::string::npos) << refused.err;

  auto upgrade = runProgram(dir, {"archive", "init", "--to", db.url()});
  ASSERT_EQ(upgrade.exitCode, 0) << upgrade.err;
  EXPECT_NE(upgrade.out.find("upgraded from 1 to version 2"), std::string::npos) << upgrade.out;
  EXPECT_EQ(pgValue(db.url(), "SELECT version FROM starbench.schema_version"), "2");
  EXPECT_NE(pgValue(db.url(), "SELECT count(*) FROM starbench.positions WHERE source_id IS NULL"), "0");

  auto unfilled = runProgram(dir, {"export", "1", "--csv", "unfilled", "--db", db.url()});
  EXPECT_NE(unfilled.exitCode, 0);
  EXPECT_NE(unfilled.err.find("archived before the archive's schema 2"), std::string::npos) << unfilled.err;
  EXPECT_NE(unfilled.err.find("archive push"), std::string::npos) << unfilled.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("unfilled")));

  auto fill = runProgram(dir, {"archive", "push", "1", "--to", db.url()});
  ASSERT_EQ(fill.exitCode, 0) << fill.err;
  EXPECT_EQ(pgValue(db.url(), "SELECT count(*) FROM starbench.positions WHERE source_id IS NULL"), "0");
  EXPECT_EQ(pgValue(db.url(), "SELECT count(*) FROM starbench.sequences WHERE source_id IS NULL"), "0");
  auto fromFile = runProgram(dir, {"export", "1", "--csv", "file-csv"});
  ASSERT_EQ(fromFile.exitCode, 0) << fromFile.err;
  auto fromArchive = runProgram(dir, {"export", "1", "--csv", "archive-csv", "--db", db.url()});
  ASSERT_EQ(fromArchive.exitCode, 0) << fromArchive.err;
  expectSameFiles(dir.file("file-csv"), dir.file("archive-csv"));
}

}  // namespace
}  // namespace sb::testing
