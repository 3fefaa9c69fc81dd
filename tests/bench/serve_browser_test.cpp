// The live page in a real headless Chromium: while `starbench run` writes a session on a
// real-time bench (configs/benches/fast.toml: the simulated instruments served on loopback on the
// steady clock, 50 Hz frames, so the run lasts seconds), the session's page served by
// `starbench serve` shows the position count rising and the S-curve plot growing, without a
// reload and with no console error; and the same while a replayed session is written. A screenshot is kept in
// the test's directory while it runs (STARBENCH_KEEP_SCREENSHOT=DIR copies it there).

#include <gtest/gtest.h>
#include <signal.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>

#include "bench/program_test_support.h"
#include "bench/serve_test_support.h"
#include "support/browser_probe.h"

namespace sb::testing {
namespace {

using nlohmann::json;

// The first number of "12 / 80".
int countOf(const json& sample) {
  const std::string text = sample[0].get<std::string>();
  return text.empty() || text[0] < '0' || text[0] > '9' ? -1 : std::stoi(text);
}

// Samples the live page of `session` six times a second apart and checks what an operator would
// see: the position count rising (on at least two polls), never falling, the plot growing, the
// page polling without a reload, the planned count shown, and no console or fetch error.
void expectTheLivePageFollows(const ServeProgram& serve, const Workdir& dir, int session, int planned,
                              const std::string& screenshotName) {
  sb::testing::BrowserProbeRequest request;
  request.url = serve.url + "sessions/" + std::to_string(session);
  request.waitUntil = "window.starbench && window.starbench.polls >= 1 && window.starbench.live";
  request.sample =
      "[document.getElementById('positions-done').textContent, "
      "Number(document.getElementById('scurve').dataset.points), window.starbench.live, "
      "window.starbench.polls]";
  request.samples = 6;
  request.sampleIntervalMs = 1000;
  request.evals = {"window.starbench.errors", "document.getElementById('progress-title').textContent",
                   "document.querySelectorAll('#scurve circle').length"};
  request.screenshotPng = dir.file(screenshotName).string();
  auto report = sb::testing::probeInBrowser(request);
  ASSERT_TRUE(report) << report.error();
  const json& r = *report;
  EXPECT_EQ(r["http_status"], 200);
  EXPECT_TRUE(r["console_errors"].empty()) << r["console_errors"].dump();
  EXPECT_TRUE(r["eval"][0].empty()) << "the page's own fetch errors: " << r["eval"][0].dump();
  ASSERT_EQ(r["samples"].size(), 6u) << r.dump();
  const json& s = r["samples"];
  // Rising, never falling, and polled without a reload (the poll count keeps growing).
  int rises = 0;
  for (std::size_t i = 1; i < s.size(); ++i) {
    EXPECT_GE(countOf(s[i]), countOf(s[i - 1])) << s.dump();
    EXPECT_GE(s[i][1].get<int>(), s[i - 1][1].get<int>()) << s.dump();
    EXPECT_GE(s[i][3].get<int>(), s[i - 1][3].get<int>()) << s.dump();
    rises += countOf(s[i]) > countOf(s[i - 1]) ? 1 : 0;
  }
  EXPECT_GE(rises, 2) << "the position count rose on at least two polls: " << s.dump();
  EXPECT_GT(s.back()[1].get<int>(), s.front()[1].get<int>()) << "the plot grew: " << s.dump();
  // Polled without a reload: the page's own poll count grew. Not at every sample: under the
  // sanitizers a poll can take longer than the one second between two samples.
  EXPECT_GT(s.back()[3].get<int>(), s.front()[3].get<int>()) << s.dump();
  EXPECT_NE(s.front()[0].get<std::string>().find(" / " + std::to_string(planned)), std::string::npos)
      << "planned count shown";
  EXPECT_TRUE(std::filesystem::exists(dir.file(screenshotName)));
  if (const char* keep = std::getenv("STARBENCH_KEEP_SCREENSHOT"); keep && *keep) {
    std::filesystem::copy_file(dir.file(screenshotName), std::filesystem::path(keep) / screenshotName,
                               std::filesystem::copy_options::overwrite_existing);
  }
}

TEST(ServeBrowser, TheLivePageShowsPositionsArrivingAndThePlotGrowing) {
  if (programPath().empty()) GTEST_SKIP() << "STARBENCH_EXE is not set (run through ctest)";
  Workdir dir;
  // A first session on the embedded bench (simulated time, instant) creates the store to serve.
  dir.write("first.toml", shortScurveCampaign(8, 4, 0.004));
  const ProgramResult first = runProgram(dir, {"run", "first.toml", "--db", "store.sqlite", "--quiet"});
  ASSERT_EQ(first.exitCode, 0) << first.err;
  ServeProgram serve = startServe(dir, "store.sqlite");
  ASSERT_NE(serve.port, 0);

  // The live one: 80 positions of 4 samples at 50 Hz, about 16 s on the real-time bench.
  dir.write("live.toml", shortScurveCampaign(80, 4, 0.001));
  const std::string bench = (sourceDir() / "configs" / "benches" / "fast.toml").string();
  Program run(dir, {"run", "live.toml", "--bench", bench, "--db", "store.sqlite", "--quiet"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  bool started = false;
  while (!started && std::chrono::steady_clock::now() < deadline) {
    const HttpReply reply = httpRequest(serve.port, "GET", "/api/sessions/2/progress");
    started = reply.status == 200 && json::parse(reply.body)["live"] == true;
    if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(started) << "session 2 never became live";

  expectTheLivePageFollows(serve, dir, 2, 80, "live.png");

  const ProgramResult ran = run.wait();
  EXPECT_EQ(ran.exitCode, 0) << ran.err;

  // The same page once the run has ended and stored its analysis: the session's report, with
  // its S-curve figure drawn by the server, and no script polling.
  sb::testing::BrowserProbeRequest done;
  done.url = serve.url + "sessions/2";
  done.waitUntil = "document.readyState === 'complete' && Array.from(document.images).every(i => i.complete)";
  done.evals = {"document.body.dataset.page", "document.getElementById('scurves') !== null",
                "document.images.length", "window.starbench.polls"};
  auto after = sb::testing::probeInBrowser(done);
  ASSERT_TRUE(after) << after.error();
  EXPECT_TRUE((*after)["console_errors"].empty()) << (*after)["console_errors"].dump();
  EXPECT_EQ((*after)["eval"][0], "report");
  EXPECT_EQ((*after)["eval"][1], true);
  EXPECT_GT((*after)["eval"][2].get<int>(), 0);
  EXPECT_EQ((*after)["eval"][3], 0) << "a finished session's page does not poll";
  for (const auto& img : (*after)["images"]) EXPECT_GT(img["naturalWidth"].get<int>(), 0) << img.dump();
  serve.program->signal(SIGTERM);
  EXPECT_EQ(serve.program->wait().exitCode, 0);
}

}  // namespace
}  // namespace sb::testing

namespace sb::testing {
namespace {

// The same live page on real data: a recorded session replayed as a bench (`starbench replay
// --speed K`, issue 10's replay device) writes a new session at K times the recorded pace while
// the page follows it.
TEST(ServeBrowser, TheLivePageFollowsAReplayedSessionAtHighSpeed) {
  if (programPath().empty()) GTEST_SKIP() << "STARBENCH_EXE is not set (run through ctest)";
  Workdir dir;
  // Recorded on the embedded bench (simulated time): 80 positions of 4 samples at 5 Hz, about
  // 80 s of recorded time, so that --speed 4 replays it in about 20 s: long enough that a
  // browser started on a loaded machine (CI: 2 cores, tests in parallel) still sees it live.
  dir.write("recorded.toml", shortScurveCampaign(80, 4, 0.001));
  const ProgramResult recorded = runProgram(dir, {"run", "recorded.toml", "--db", "store.sqlite", "--quiet"});
  ASSERT_EQ(recorded.exitCode, 0) << recorded.err;
  ServeProgram serve = startServe(dir, "store.sqlite");
  ASSERT_NE(serve.port, 0);

  Program replay(dir, {"replay", "1", "--db", "store.sqlite", "--speed", "4", "--quiet"});
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  bool started = false;
  while (!started && std::chrono::steady_clock::now() < deadline) {
    const HttpReply reply = httpRequest(serve.port, "GET", "/api/sessions/2/progress");
    started = reply.status == 200 && json::parse(reply.body)["live"] == true;
    if (!started) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(started) << "the replayed session 2 never became live";
  expectTheLivePageFollows(serve, dir, 2, 80, "replay.png");
  const ProgramResult replayed = replay.wait();
  EXPECT_EQ(replayed.exitCode, 0) << replayed.err;
  serve.program->signal(SIGTERM);
  EXPECT_EQ(serve.program->wait().exitCode, 0);
}

}  // namespace
}  // namespace sb::testing
