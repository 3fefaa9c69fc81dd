// End-to-end: hostile configuration files and hostile export / log destinations, run through the
// starbench program as a separate process.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "acquisition/bench_config.h"
#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

std::string repeat(const std::string& piece, int times) {
  std::string out;
  out.reserve(piece.size() * static_cast<std::size_t>(times));
  for (int i = 0; i < times; ++i) out += piece;
  return out;
}

std::string campaignPath(const std::string& name) {
  return (sourceDir() / "configs" / "campaigns" / name).string();
}

struct HostileCase {
  std::string name;
  std::string text;
  std::string expected;  // in stderr, after "<file>:"
};

std::string slurp(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string replaceCount(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The first two are appended, not `"a" + repeat(...)`: GCC 12 at -O3 warns a false -Wrestrict on
// that.
std::vector<HostileCase> hostileCases() {
  return {
      {"dotted.toml", std::string("a").append(repeat(".a", 35000)).append(" = 1\n"),
       "1: a dotted key or table header with more than 32 parts"},
      {"header.toml", std::string("[").append(repeat("a.", 35000)).append("a]\n"),
       "1: a dotted key or table header with more than 32 parts"},
      {"arrays.toml", "x = " + repeat("[", 35000) + repeat("]", 35000) + "\n",
       "1: arrays and inline tables nested more than 32 deep"},
      {"tables.toml", "x = " + repeat("{a = ", 35000) + "1" + repeat("}", 35000) + "\n",
       "1: arrays and inline tables nested more than 32 deep"},
      {"huge.toml", repeat("# " + repeat("x", 97) + "\n", 20000),
       "10486: the file goes on past 1048576 bytes (1 MiB) here; it is 2000000 bytes"},
      {"key.toml", repeat("k", 1000000) + " = 1\n",
       "1: a key of 1000000 bytes, longer than the 256 bytes allowed"},
  };
}

// Before the bounds, the first four crashed the program (exit 139, a stack overflow in toml++).
TEST(HostileFiles, CampaignBeyondTheBoundsExitsTwoWithFileAndLine) {
  Workdir dir;
  for (const auto& c : hostileCases()) {
    dir.write(c.name, c.text);
    const auto r = runProgram(dir, {"run", c.name, "--dry-run"});
    EXPECT_EQ(r.signal, 0) << c.name;
    EXPECT_EQ(r.exitCode, 2) << c.name << ": " << r.err.substr(0, 300);
    EXPECT_NE(r.err.find(c.name + ":" + c.expected), std::string::npos)
        << c.name << ": " << r.err.substr(0, 300);
    EXPECT_LT(r.err.size(), 300u) << c.name << ": echoed input is cut";
  }
}

TEST(HostileFiles, BenchFileBeyondTheBoundsExitsTwoWithFileAndLine) {
  Workdir dir;
  for (const auto& c : hostileCases()) {
    dir.write(c.name, c.text);
    const auto r =
        runProgram(dir, {"run", campaignPath("scurve-center-x.toml"), "--bench", c.name, "--dry-run"});
    EXPECT_EQ(r.signal, 0) << c.name;
    EXPECT_EQ(r.exitCode, 2) << c.name << ": " << r.err.substr(0, 300);
    EXPECT_NE(r.err.find(c.name + ":" + c.expected), std::string::npos)
        << c.name << ": " << r.err.substr(0, 300);
    EXPECT_LT(r.err.size(), 300u) << c.name << ": echoed input is cut";
  }
}

// A short S-curve on the embedded bench: enough for a session to export and a log to write.
constexpr const char* kShortCampaign = R"(
[campaign]
name = "short"
[[procedure]]
type = "scurve"
axis = "outer"
start_deg = 0.0
step_deg = 0.001
count = 25
samples = 3
)";

TEST(HostileFiles, SessionLogIsNeverAppendedThroughALink) {
  Workdir dir;
  dir.write("short.toml", kShortCampaign);
  dir.write("precious.txt", "precious\n");
  std::filesystem::create_symlink(dir.file("precious.txt"), dir.file("starbench.sqlite.session-1.log"));
  const auto r = runProgram(dir, {"run", "short.toml", "--quiet"});
  EXPECT_EQ(r.exitCode, 0) << r.err;  // the measurement goes on without its log
  EXPECT_NE(r.err.find("session log not written: starbench.sqlite.session-1.log is a symbolic link"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(slurp(dir.file("precious.txt")), "precious\n");
  EXPECT_EQ(r.lastOutLine(), "session 1");
}

TEST(HostileFiles, ExportRefusesLinksAndNonEmptyDirectories) {
  Workdir dir;
  dir.write("short.toml", kShortCampaign);
  ASSERT_EQ(runProgram(dir, {"run", "short.toml", "--quiet"}).exitCode, 0);
  dir.write("precious.txt", "precious\n");
  std::filesystem::create_directories(dir.file("out"));
  std::filesystem::create_symlink(dir.file("precious.txt"), dir.file("out") / "sessions.csv");

  // Not empty (the link is an entry): refused, naming --force.
  auto r = runProgram(dir, {"export", "1", "--csv", "out"});
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("directory out is not empty"), std::string::npos) << r.err;
  // --force: still never through the link.
  r = runProgram(dir, {"export", "1", "--csv", "out", "--force"});
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_NE(r.err.find("out/sessions.csv is a symbolic link"), std::string::npos) << r.err;
  EXPECT_EQ(slurp(dir.file("precious.txt")), "precious\n");

  // A new directory, then again with --force over the first export.
  r = runProgram(dir, {"export", "1", "--csv", "fresh"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(slurp(dir.file("fresh") / "sessions.csv").find("short"), std::string::npos);
  EXPECT_EQ(runProgram(dir, {"export", "1", "--csv", "fresh"}).exitCode, 2);
  EXPECT_EQ(runProgram(dir, {"export", "1", "--csv", "fresh", "--force"}).exitCode, 0);
}

// Before: a 0.28 px scan passed --dry-run and was refused by the analysis after the measurement;
// a 555,580 h plan passed silently.
TEST(HostileFiles, DryRunRefusesAnUnanalysableScanAndWarnsOfAWeekLongPlan) {
  Workdir dir;
  const std::string tiny =
      std::string(kShortCampaign).replace(std::string(kShortCampaign).find("0.001"), 5, "0.0004");
  dir.write("tiny.toml", replaceCount(tiny, "count = 25", "count = 15"));
  auto r = runProgram(dir, {"run", "tiny.toml", "--dry-run"});
  EXPECT_EQ(r.exitCode, 2) << r.err;
  EXPECT_NE(r.err.find("tiny.toml:9: procedure[1].count = 15 makes the scan of \"scurve-1\" span 0.284 px"),
            std::string::npos)
      << r.err;
  dir.write("tiny-off.toml", replaceCount(tiny, "count = 25", "count = 15\nanalyse = false"));
  EXPECT_EQ(runProgram(dir, {"run", "tiny-off.toml", "--dry-run"}).exitCode, 0);

  // 50 positions x 100001 frames at 5 Hz: 11.6 days.
  const std::string longer = replaceCount(kShortCampaign, "count = 25", "count = 50");
  dir.write("long.toml", replaceCount(longer + "[sampling]\nmax_frames_per_position = 100000\n",
                                      "samples = 3", "samples = 100000"));
  r = runProgram(dir, {"run", "long.toml", "--dry-run"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("starbench run: warning: the plan is estimated to take"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("more than 7 days"), std::string::npos) << r.err;
}

// Before: a session on the embedded bench stored an empty bench text, re-read as whatever the
// defaults are at the time of reading.
TEST(HostileFiles, EverySessionStoresItsEffectiveBenchAndALegacyOneIsNamed) {
  Workdir dir;
  dir.write("short.toml", kShortCampaign);
  ASSERT_EQ(runProgram(dir, {"run", "short.toml", "--quiet"}).exitCode, 0);
  const std::string benchFile = (sourceDir() / "configs" / "benches" / "sim.toml").string();
  ASSERT_EQ(runProgram(dir, {"run", "short.toml", "--bench", benchFile, "--quiet"}).exitCode, 0);
  {
    auto store = db::Store::openReadOnly(dir.file("starbench.sqlite"));
    ASSERT_TRUE(store);
    const auto embedded = store->session(1);
    ASSERT_TRUE(embedded);
    const auto parsed = acq::parseBenchConfig(embedded->info.benchText, "stored");
    ASSERT_TRUE(parsed) << parsed.error().message;
    EXPECT_EQ(*parsed, acq::defaultBenchConfig());
    EXPECT_NE(embedded->benchSha256,
              "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");  // sha256("")
    const auto fromFile = store->session(2);
    ASSERT_TRUE(fromFile);
    ASSERT_TRUE(acq::parseBenchConfig(fromFile->info.benchText, "stored"));
    // The file as written, comments and all, kept after the effective text.
    EXPECT_NE(fromFile->info.benchText.find("# ---- the bench file as written"), std::string::npos);
    EXPECT_NE(fromFile->info.benchText.find("# [sensor.sim.optics]"), std::string::npos);
  }
  EXPECT_EQ(runProgram(dir, {"show", "1"}).out.find("legacy"), std::string::npos);

  // A legacy session: its bench text as older versions stored it.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(dir.file("starbench.sqlite").c_str(), &db), SQLITE_OK);
  EXPECT_EQ(sqlite3_exec(db, "UPDATE sessions SET bench_text = '' WHERE id = 1", nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  const std::string note = "bench text empty (legacy session): read with the built-in simulated bench";
  auto r = runProgram(dir, {"show", "1"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("note: " + note), std::string::npos) << r.out;
  r = runProgram(dir, {"analyse", "1"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.err.find("note: session 1: " + note), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sb::testing
