// The archive through the program: `archive init`, `archive push`, then the reading commands on
// `--db postgresql://...`: `sessions` with its filters, `show`, `history`, and `analyse`, whose
// numbers from the archive are the numbers from the file to the last digit.

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "archive_test_support.h"
#include "bench/program_test_support.h"

namespace sb::testing {
namespace {

using sb::testing::ArchiveDatabase;

std::string campaignText() {
  return archiveCampaign("small", 5, centerXScurve(0.0004, 60) + calibrationGrid3x3());
}

// The analysis JSON without the session number (a file's and the archive's differ).
std::string withoutSession(const std::string& line) {
  auto j = nlohmann::json::parse(line, nullptr, false);
  if (j.is_discarded()) return "not JSON: " + line;
  j.erase("session");
  return j.dump();
}

TEST(ArchiveProgram, PushedSessionsReadFromTheArchiveAsFromTheFile) {
  ArchiveDatabase db;
  Workdir dir;
  dir.write("small.toml", campaignText());
  auto run = runProgram(dir, {"run", "small.toml", "--quiet"});
  ASSERT_EQ(run.exitCode, 0) << run.err;

  auto init = runProgram(dir, {"archive", "init", "--to", db.url()});
  ASSERT_EQ(init.exitCode, 0) << init.err;
  EXPECT_NE(init.out.find("created at version 2"), std::string::npos) << init.out;
  auto push = runProgram(dir, {"archive", "push", "--all", "--to", db.url()});
  ASSERT_EQ(push.exitCode, 0) << push.err;
  EXPECT_NE(push.out.find("session 1 ("), std::string::npos) << push.out;
  auto again = runProgram(dir, {"archive", "push", "1", "--to", db.url()});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_NE(again.out.find("nothing to add"), std::string::npos) << again.out;

  auto fromFile = runProgram(dir, {"analyse", "1", "--json"});
  ASSERT_EQ(fromFile.exitCode, 0) << fromFile.err;
  auto fromArchive = runProgram(dir, {"analyse", "1", "--json", "--db", db.url()});
  ASSERT_EQ(fromArchive.exitCode, 0) << fromArchive.err;
  EXPECT_EQ(withoutSession(fromArchive.lastOutLine()), withoutSession(fromFile.lastOutLine()));

  auto listed = runProgram(dir, {"sessions", "--db", db.url(), "--bench", "sim"});
  ASSERT_EQ(listed.exitCode, 0) << listed.err;
  EXPECT_NE(listed.out.find("small.toml"), std::string::npos) << listed.out;
  auto none = runProgram(dir, {"sessions", "--db", db.url(), "--sensor", "no-such-serial"});
  ASSERT_EQ(none.exitCode, 0) << none.err;
  EXPECT_EQ(none.out.find("small.toml"), std::string::npos) << none.out;
  auto later = runProgram(dir, {"sessions", "--db", db.url(), "--since", "2999-01-01"});
  EXPECT_EQ(later.out.find("small.toml"), std::string::npos) << later.out;

  auto shown = runProgram(dir, {"show", "1", "--db", db.url()});
  ASSERT_EQ(shown.exitCode, 0) << shown.err;
  EXPECT_NE(shown.out.find("uuid "), std::string::npos) << shown.out;
  EXPECT_NE(shown.out.find("analysis run"), std::string::npos) << shown.out;
  auto missing = runProgram(dir, {"show", "7", "--db", db.url()});
  EXPECT_NE(missing.exitCode, 0);
  EXPECT_NE(missing.err.find("no session 7"), std::string::npos) << missing.err;

  // The sensor's serial as the simulated bench states it, read from the archive's listing.
  auto history = runProgram(dir, {"history", "--sensor", "SIM-0001", "--db", db.url()});
  ASSERT_EQ(history.exitCode, 0) << history.err;
  auto historyFile = runProgram(dir, {"history", "--sensor", "SIM-0001"});
  ASSERT_EQ(historyFile.exitCode, 0) << historyFile.err;
  EXPECT_EQ(history.out.find("amplitude") != std::string::npos,
            historyFile.out.find("amplitude") != std::string::npos);
}

TEST(ArchiveProgram, BadUrlsAndAnUnreachableServerAreOneClearErrorWithoutThePassword) {
  Workdir dir;
  auto notUrl = runProgram(dir, {"archive", "init", "--to", "lab-server"});
  EXPECT_EQ(notUrl.exitCode, 2);
  EXPECT_NE(notUrl.err.find("postgresql:// URL"), std::string::npos) << notUrl.err;
  auto down =
      runProgram(dir, {"archive", "init", "--to", "postgresql://lab:hunter2@/x?host=/nonexistent&port=1"});
  EXPECT_EQ(down.exitCode, 1);
  EXPECT_EQ(down.err.find("hunter2"), std::string::npos) << down.err;
  EXPECT_NE(down.err.find("cannot connect"), std::string::npos) << down.err;
  auto lines = 0;
  for (char c : down.err) lines += c == '\n';
  EXPECT_EQ(lines, 1) << down.err;
}

}  // namespace
}  // namespace sb::testing
