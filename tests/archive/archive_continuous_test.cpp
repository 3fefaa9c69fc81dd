// The continuous push of a running session ([archive] in the bench file, bench/src/archive_pusher.h)
// through the program, against real servers: push = "position" and "end" leave the archive equal to
// the file; a password in the URL is refused at validation; the server stopped in the middle of a
// campaign's continuous push (the campaign completes, the outage is an event, `archive push`
// drains it after the restart), and a server that comes back during the run (the worker drains it
// itself). "Equal" is what the push tests use: another push changes no archived row, and every
// sample of the file is there.
//
// The outage tests stop their own server (pg_server.sh pause / resume), not the shared one, and
// run on the served fast bench in real time so that the campaign is still running while they act
// (12 positions of about half a second; the server stops or starts in a fraction of it); they wait
// on conditions, never on the clock.

#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "acquisition/bench_config.h"
#include "acquisition/bench_config_text.h"
#include "archive_test_support.h"
#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

using sb::testing::ArchiveDatabase;
using sb::testing::archiveSourceDir;
using sb::testing::pgValue;

std::string campaignText() {
  return archiveCampaign("continuous", 3, centerXScurve(0.002, 12));
}

std::string fileText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// A committed bench file with an [archive] table.
void writeBench(const Workdir& dir, const std::string& preset, const std::string& url,
                const std::string& push) {
  dir.write("bench.toml", fileText(sb::testing::sourceDir() / "configs" / "benches" / (preset + ".toml")) +
                              "\n[archive]\nurl = \"" + url + "\"\npush = \"" + push + "\"\n");
}

std::string archiveChecksum(const std::string& url) {
  std::string all;
  for (const char* table : {"sessions", "sequences", "positions", "samples", "raw_windows", "health_frames",
                            "link_counters", "clock_estimates", "events", "analysis_results", "analysis_runs",
                            "analysis_scurve_points", "analysis_grid_points"}) {
    all += pgValue(url, std::string("SELECT md5(coalesce(string_agg(t::text, '|' ORDER BY t::text), '')) "
                                    "FROM starbench.") +
                            table + " t");
  }
  return all;
}

long long fileCount(const std::filesystem::path& db, const std::string& what) {
  auto store = db::Store::openReadOnly(db);
  if (!store) return -1;
  auto summary = store->summary(1);
  if (!summary) return -1;
  if (what == "samples") return summary->samples;
  return summary->positions;
}

// The file's events of the archive, by kind ("" when the file or the session is not there yet).
std::string archiveEventKinds(const std::filesystem::path& db) {
  auto store = db::Store::openReadOnly(db);
  if (!store) return "";
  auto events = store->events(1);
  if (!events) return "";
  std::string kinds;
  for (const auto& e : *events)
    if (e.event.device == "archive") kinds += e.event.kind + " ";
  return kinds;
}

// Archive == file: a further push adds nothing and changes no row, and every sample is there.
void expectArchiveEqualsFile(const Workdir& dir, const std::string& url) {
  const std::string before = archiveChecksum(url);
  auto again = runProgram(dir, {"archive", "push", "--all", "--to", url});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_NE(again.out.find("nothing to add"), std::string::npos) << again.out;
  EXPECT_EQ(archiveChecksum(url), before);
  EXPECT_EQ(pgValue(url, "SELECT count(*) FROM starbench.samples"),
            std::to_string(fileCount(dir.file("starbench.sqlite"), "samples")));
  EXPECT_EQ(pgValue(url, "SELECT status FROM starbench.sessions"), "completed");
}

template <class Condition>
bool waitFor(Condition condition) {
  // Generous: a condition that holds at all holds within seconds; this only ends a hung test.
  for (int i = 0; i < 1200; ++i) {
    if (condition()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

// A server of the test's own, so that stopping it disturbs no other test.
class OwnServer {
 public:
  OwnServer()
      : dir_(std::filesystem::temp_directory_path() / ("starbench-outage-" + std::to_string(getpid()))) {
    EXPECT_EQ(script("start"), 0);
    std::ifstream in(dir_ / "url");
    std::getline(in, url_);
  }
  ~OwnServer() { script("stop"); }
  OwnServer(const OwnServer&) = delete;
  OwnServer& operator=(const OwnServer&) = delete;
  const std::string& url() const { return url_; }
  int script(const std::string& action) const {
    const std::string command = "bash '" + (archiveSourceDir() / "pg_server.sh").string() + "' " + action +
                                " '" + dir_.string() + "'";
    return std::system(command.c_str());
  }

 private:
  std::filesystem::path dir_;
  std::string url_;
};

TEST(ArchiveContinuous, PushByPositionEndsWithTheArchiveEqualToTheFile) {
  ArchiveDatabase db;
  Workdir dir;
  dir.write("c.toml", campaignText());
  writeBench(dir, "sim", db.url(), "position");
  ASSERT_EQ(runProgram(dir, {"archive", "init", "--to", db.url()}).exitCode, 0);
  auto run = runProgram(dir, {"run", "c.toml", "--bench", "bench.toml", "--quiet"});
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_NE(run.err.find("session 1 is fully archived"), std::string::npos) << run.err;
  EXPECT_EQ(run.lastOutLine(), "session 1");
  expectArchiveEqualsFile(dir, db.url());
  // The analysis stored at the end of the run went with the last push.
  EXPECT_EQ(pgValue(db.url(), "SELECT count(*) FROM starbench.analysis_runs"), "1");
}

TEST(ArchiveContinuous, PushAtTheEndEndsWithTheArchiveEqualToTheFile) {
  ArchiveDatabase db;
  Workdir dir;
  dir.write("c.toml", campaignText());
  writeBench(dir, "sim", db.url(), "end");
  ASSERT_EQ(runProgram(dir, {"archive", "init", "--to", db.url()}).exitCode, 0);
  auto run = runProgram(dir, {"run", "c.toml", "--bench", "bench.toml", "--quiet"});
  ASSERT_EQ(run.exitCode, 0) << run.err;
  EXPECT_NE(run.err.find("session 1 is fully archived"), std::string::npos) << run.err;
  expectArchiveEqualsFile(dir, db.url());
}

TEST(ArchiveContinuous, APasswordInTheBenchFilesUrlIsRefusedAtValidationWithoutShowingIt) {
  Workdir dir;
  dir.write("c.toml", campaignText());
  writeBench(dir, "sim", "postgresql://lab:hunter2@db.lab.example/archive", "position");
  auto run = runProgram(dir, {"run", "c.toml", "--bench", "bench.toml", "--dry-run"});
  EXPECT_EQ(run.exitCode, 2);
  EXPECT_NE(run.err.find("bench.toml:"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("archive.url = \"postgresql://lab:***@db.lab.example/archive\" holds a password"),
            std::string::npos)
      << run.err;
  EXPECT_EQ(run.err.find("hunter2"), std::string::npos) << run.err;
  EXPECT_FALSE(std::filesystem::exists(dir.file("starbench.sqlite")));

  writeBench(dir, "sim", "", "end");
  auto noUrl = runProgram(dir, {"run", "c.toml", "--bench", "bench.toml", "--dry-run"});
  EXPECT_EQ(noUrl.exitCode, 2);
  EXPECT_NE(noUrl.err.find("archive.url is required"), std::string::npos) << noUrl.err;
}

TEST(ArchiveContinuous, TheServerStoppedDuringACampaignLeavesTheRunWholeAndAPushDrainsItAfterTheRestart) {
  OwnServer server;
  Workdir dir;
  dir.write("c.toml", campaignText());
  writeBench(dir, "fast", server.url(), "position");
  ASSERT_EQ(runProgram(dir, {"archive", "init", "--to", server.url()}).exitCode, 0);
  Program run(dir, {"run", "c.toml", "--bench", "bench.toml", "--quiet"});
  // The continuous push is under way: positions are arriving in the archive.
  ASSERT_TRUE(waitFor([&] {
    const std::string count = pgValue(server.url(), "SELECT count(*) FROM starbench.positions");
    return !count.empty() && std::stoll(count) >= 3;
  }));
  // The server goes while most of the campaign is still to come (a position takes about half a
  // second of real time on the fast bench; the server stops in a fraction of that). The program is
  // not frozen meanwhile (SIGSTOP): its instruments' reply timeouts would expire.
  ASSERT_EQ(server.script("pause"), 0);
  auto result = run.wait();
  ASSERT_EQ(result.exitCode, 0) << result.err;
  EXPECT_NE(result.err.find("session 1 is not fully archived"), std::string::npos) << result.err;
  EXPECT_NE(result.err.find("starbench archive push 1"), std::string::npos) << result.err;
  EXPECT_EQ(fileCount(dir.file("starbench.sqlite"), "positions"), 12);
  EXPECT_NE(archiveEventKinds(dir.file("starbench.sqlite")).find("archive_unreachable"), std::string::npos);

  ASSERT_EQ(server.script("resume"), 0);
  auto drain = runProgram(dir, {"archive", "push", "1", "--to", server.url()});
  ASSERT_EQ(drain.exitCode, 0) << drain.err;
  expectArchiveEqualsFile(dir, server.url());
  EXPECT_EQ(pgValue(server.url(), "SELECT count(*) FROM starbench.events WHERE kind = 'archive_unreachable'"),
            "1");
}

TEST(ArchiveContinuous, AServerBackDuringTheRunIsDrainedByTheRunItself) {
  OwnServer server;
  Workdir dir;
  dir.write("c.toml", campaignText());
  writeBench(dir, "fast", server.url(), "position");
  ASSERT_EQ(runProgram(dir, {"archive", "init", "--to", server.url()}).exitCode, 0);
  ASSERT_EQ(server.script("pause"), 0);
  Program run(dir, {"run", "c.toml", "--bench", "bench.toml", "--quiet"});
  // The worker's first push, at the session's start, finds the server gone.
  ASSERT_TRUE(waitFor([&] {
    return archiveEventKinds(dir.file("starbench.sqlite")).find("archive_unreachable") != std::string::npos;
  }));
  ASSERT_EQ(server.script("resume"), 0);
  auto result = run.wait();
  ASSERT_EQ(result.exitCode, 0) << result.err;
  EXPECT_NE(result.err.find("session 1 is fully archived"), std::string::npos) << result.err;
  // The outage is a warning of the session's log (stderr has only the closing line without -v).
  const std::string log = fileText(dir.file("starbench.sqlite.session-1.log"));
  EXPECT_NE(log.find("[warning] archive: "), std::string::npos) << log;
  EXPECT_NE(log.find("reachable again"), std::string::npos) << log;
  EXPECT_EQ(archiveEventKinds(dir.file("starbench.sqlite")), "archive_unreachable archive_reconnected ");
  expectArchiveEqualsFile(dir, server.url());
  EXPECT_EQ(pgValue(server.url(),
                    "SELECT string_agg(kind, ' ' ORDER BY source_id) FROM starbench.events "
                    "WHERE device = 'archive'"),
            "archive_unreachable archive_reconnected");
}

}  // namespace
}  // namespace sb::testing

namespace sb::acq {
namespace {

TEST(ArchiveBenchConfig, TheTableIsReadCheckedAndWrittenBack) {
  auto none = parseBenchConfig("", "bench.toml");
  ASSERT_TRUE(none) << none.error().message;
  EXPECT_EQ(none->archive.push, ArchivePush::Manual);
  EXPECT_TRUE(none->archive.url.empty());

  const std::string text =
      "[archive]\nurl = \"postgresql://starbench@db/lab?sslmode=require\"\npush = \"end\"\n";
  auto cfg = parseBenchConfig(text, "bench.toml");
  ASSERT_TRUE(cfg) << cfg.error().message;
  EXPECT_EQ(cfg->archive.url, "postgresql://starbench@db/lab?sslmode=require");
  EXPECT_EQ(cfg->archive.push, ArchivePush::End);
  auto again = parseBenchConfig(benchConfigToToml(*cfg), "written.toml");
  ASSERT_TRUE(again) << again.error().message;
  EXPECT_EQ(*again, *cfg);

  auto notPg = parseBenchConfig("[archive]\nurl = \"mysql://db/lab\"\n", "bench.toml");
  ASSERT_FALSE(notPg);
  EXPECT_NE(notPg.error().message.find(
                "bench.toml:2: archive.url = \"mysql://db/lab\" must be a postgresql:// URL"),
            std::string::npos)
      << notPg.error().message;
  auto keyword = parseBenchConfig("[archive]\nurl = \"postgresql:///lab?password=hunter2\"\n", "bench.toml");
  ASSERT_FALSE(keyword);
  EXPECT_NE(keyword.error().message.find("bench.toml:2: "), std::string::npos) << keyword.error().message;
  EXPECT_EQ(keyword.error().message.find("hunter2"), std::string::npos) << keyword.error().message;
  auto badPush =
      parseBenchConfig("[archive]\nurl = \"postgresql:///lab\"\npush = \"sometimes\"\n", "bench.toml");
  ASSERT_FALSE(badPush);
  EXPECT_NE(badPush.error().message.find("bench.toml:3: archive.push"), std::string::npos)
      << badPush.error().message;
}

}  // namespace
}  // namespace sb::acq
