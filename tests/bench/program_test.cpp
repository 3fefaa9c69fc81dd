// End-to-end tests of the starbench program: each runs the built executable as a separate
// process in a fresh temporary working directory and checks its output, exit code and store.

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

std::string campaign(const std::string& name) {
  return (sourceDir() / "configs" / "campaigns" / name).string();
}

// The stored positions of a session's only sequence, checked for what every run must give.
struct StoredScan {
  std::vector<double> outerDeg;
  std::vector<std::int64_t> ordinals;
  std::vector<std::size_t> samples;
};

StoredScan storedScan(const std::filesystem::path& db, db::SessionId session) {
  StoredScan scan;
  auto store = db::Store::openReadOnly(db);
  EXPECT_TRUE(store.has_value()) << (store ? "" : store.error().message);
  if (!store) return scan;
  auto sequences = store->sequences(session);
  EXPECT_TRUE(sequences.has_value());
  if (!sequences || sequences->size() != 1) return scan;
  for (const auto& p : sequences->front().positions) {
    scan.outerDeg.push_back(p.position.record.commandedOuterDeg);
    scan.ordinals.push_back(p.position.record.ordinal);
    scan.samples.push_back(p.stats.count);
  }
  return scan;
}

void expectFullScurveScan(const StoredScan& scan) {
  ASSERT_EQ(scan.ordinals.size(), 150u);
  const std::set<std::int64_t> unique(scan.ordinals.begin(), scan.ordinals.end());
  EXPECT_EQ(unique.size(), 150u) << "duplicate positions";
  for (std::size_t i = 0; i < scan.samples.size(); ++i) EXPECT_EQ(scan.samples[i], 20u) << "position " << i;
  for (std::size_t i = 1; i < scan.outerDeg.size(); ++i) {
    EXPECT_NEAR(scan.outerDeg[i] - scan.outerDeg[i - 1], 0.0004, 1e-9) << "position " << i;
  }
}

void waitForPositions(const Program& program, int count) {
  // Bounded: the simulated campaign takes about a second in all.
  for (int i = 0; i < 20000; ++i) {
    const std::string out = program.stdoutSoFar();
    int done = 0;
    for (std::size_t at = out.find("\"position_done\""); at != std::string::npos;
         at = out.find("\"position_done\"", at + 1)) {
      ++done;
    }
    if (done >= count) return;
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  FAIL() << "the run never reached " << count << " positions";
}

class ProgramTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (programPath().empty() || sourceDir().empty()) {
      GTEST_FAIL() << "STARBENCH_EXE and STARBENCH_SOURCE_DIR must be set (ctest sets them)";
    }
  }
  Workdir dir_;
};

TEST_F(ProgramTest, ModelScurveJsonHasTheModelAndCurve) {
  auto r = runProgram(dir_, {"model", "scurve", "--json"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  for (const char* key :
       {"sigma_px", "fill_factor", "side", "amplitude_px", "phase_rad", "offset_px", "curve"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_DOUBLE_EQ(j["sigma_px"].get<double>(), 0.5);
  EXPECT_EQ(j["curve"].size(), 51u);  // x0 = 0.02 i, i = 0..50
  EXPECT_GT(std::abs(j["amplitude_px"].get<double>()), 0.0);
}

TEST_F(ProgramTest, ModelScurveBadOptionsAreUsageErrors) {
  EXPECT_EQ(runProgram(dir_, {"model", "scurve", "--fill-factor", "1.5"}).exitCode, 2);
  EXPECT_EQ(runProgram(dir_, {"model", "scurve", "--side", "diagonal"}).exitCode, 2);
  auto r = runProgram(dir_, {"model", "scurve", "--threshold", "3"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--threshold needs --energy"), std::string::npos) << r.err;
  EXPECT_EQ(runProgram(dir_, {"model", "scurve", "--no-such-option"}).exitCode, 2);
}

TEST_F(ProgramTest, DryRunPrintsThePlanAndStoresNothing) {
  auto r = runProgram(dir_, {"run", campaign("scurve-center-x.toml"), "--dry-run"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(r.out.find("150 positions"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("3000 samples"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Estimated duration"), std::string::npos) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir_.file("starbench.sqlite")));
}

TEST_F(ProgramTest, ConfigErrorsExitTwoNamingFileLineAndKey) {
  const std::string good = readFile(campaign("scurve-center-x.toml"));
  struct Case {
    std::string name;
    std::string text;
    std::string expected;
  };
  const std::vector<Case> cases{
      {"step.toml", replaceOnce(good, "step_deg = 0.0004", "step_deg = 0.000001"),
       "step.toml:37: procedure[1].step_deg = 0.000001 is below the turntable resolution"},
      {"key.toml", replaceOnce(good, "reject_saturated = true", "reject_saturatd = true"),
       "unknown key sampling.reject_saturatd"},
      {"range.toml", replaceOnce(good, "start_deg = 0.0", "start_deg = 500.0"),
       "range.toml:36: procedure[1].start_deg = 500.0 is outside"},
      {"syntax.toml", "[campaign\nname = 1\n", "syntax.toml:1: TOML syntax error"},
  };
  for (const auto& c : cases) {
    dir_.write(c.name, c.text);
    auto r = runProgram(dir_, {"run", c.name});
    EXPECT_EQ(r.exitCode, 2) << c.name;
    EXPECT_NE(r.err.find(c.expected), std::string::npos) << c.name << ": " << r.err;
    EXPECT_TRUE(r.out.empty()) << c.name << ": " << r.out;
  }
  auto missing = runProgram(dir_, {"run", "missing.toml"});
  EXPECT_EQ(missing.exitCode, 2);
  EXPECT_NE(missing.err.find("missing.toml"), std::string::npos) << missing.err;
  // Nothing was stored (and nothing moved): no store was even created.
  EXPECT_FALSE(std::filesystem::exists(dir_.file("starbench.sqlite")));
}

TEST_F(ProgramTest, ScurveCampaignStoresTheScanAndRecoversAnScurve) {
  auto r = runProgram(dir_, {"run", campaign("scurve-center-x.toml"), "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.lastOutLine(), "session 1");
  expectFullScurveScan(storedScan(dir_.file("starbench.sqlite"), 1));

  // The printed analysis: an S-curve of a few hundredths of a pixel, improved by compensation.
  std::smatch m;
  const std::regex amplitude(R"(A = ([0-9.]+) px)");
  ASSERT_TRUE(std::regex_search(r.out, m, amplitude)) << r.out;
  const double amplitudePx = std::stod(m[1]);
  EXPECT_GT(amplitudePx, 0.01);
  EXPECT_LT(amplitudePx, 0.2);
  const std::regex improvement(R"(std before ([0-9.]+) px, after ([0-9.]+) px, improvement ([0-9.]+) %)");
  ASSERT_TRUE(std::regex_search(r.out, m, improvement)) << r.out;
  EXPECT_GT(std::stod(m[1]), 0.02);  // the paper measured 0.048 px at the centre
  EXPECT_LT(std::stod(m[1]), 0.1);
  EXPECT_GT(std::stod(m[3]), 0.0);

  // Stored as one analysis run, and `analyse` (replay) prints the very same numbers.
  auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
  ASSERT_TRUE(store.has_value());
  auto runs = store->analysisRuns(1);
  ASSERT_TRUE(runs.has_value());
  ASSERT_EQ(runs->size(), 1u);
  const auto stored = nlohmann::json::parse(runs->front().resultJson);
  ASSERT_EQ(stored["sequences"].size(), 1u);
  EXPECT_EQ(stored["sequences"][0]["procedure"], "scurve");
  EXPECT_GT(stored["sequences"][0]["improvement_pct"].get<double>(), 0.0);
  auto again = runProgram(dir_, {"analyse", "1"});
  ASSERT_EQ(again.exitCode, 0) << again.err;
  EXPECT_NE(r.out.find(again.out), std::string::npos) << "live:\n" << r.out << "replayed:\n" << again.out;

  EXPECT_TRUE(std::filesystem::exists(dir_.file("starbench.sqlite.session-1.log")));
}

TEST_F(ProgramTest, SessionsShowAndExport) {
  ASSERT_EQ(
      runProgram(dir_, {"run", campaign("scurve-center-x.toml"), "--quiet", "--db", "bench.db"}).exitCode, 0);
  auto list = runProgram(dir_, {"sessions", "--db", "bench.db"});
  ASSERT_EQ(list.exitCode, 0) << list.err;
  EXPECT_NE(list.out.find("completed"), std::string::npos) << list.out;
  EXPECT_NE(list.out.find("3000"), std::string::npos) << list.out;

  auto show = runProgram(dir_, {"show", "1", "--db", "bench.db"});
  ASSERT_EQ(show.exitCode, 0) << show.err;
  EXPECT_NE(show.out.find("session 1: completed"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("150 positions (150 complete, 0 failed), 3000 samples"), std::string::npos)
      << show.out;
  EXPECT_NE(show.out.find("sequence 0 'center-x'"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("analysis run 1"), std::string::npos) << show.out;
  EXPECT_NE(show.out.find("improvement_pct"), std::string::npos) << show.out;

  auto exported = runProgram(dir_, {"export", "1", "--csv", "csv", "--db", "bench.db"});
  ASSERT_EQ(exported.exitCode, 0) << exported.err;
  const std::string samples = readFile(dir_.file("csv/samples.csv"));
  std::size_t lines = 0;
  for (char c : samples) lines += c == '\n' ? 1 : 0;
  EXPECT_EQ(lines, 3001u);  // header + 150 x 20

  EXPECT_EQ(runProgram(dir_, {"show", "7", "--db", "bench.db"}).exitCode, 2);
  EXPECT_EQ(runProgram(dir_, {"sessions", "--db", "nothing-here.db"}).exitCode, 2);
}

TEST_F(ProgramTest, SigintStopsAtAPositionBoundaryAsInterruptedAndResumeCompletes) {
  Program run(dir_, {"run", campaign("scurve-center-x.toml"), "--json"});
  waitForPositions(run, 20);
  run.signal(SIGINT);
  auto r = run.wait();
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(r.lastOutLine(), R"({"event":"session","session":1})");
  {
    auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
    ASSERT_TRUE(store.has_value());
    auto session = store->session(1);
    ASSERT_TRUE(session.has_value());
    EXPECT_EQ(session->status, db::SessionStatus::Interrupted);
    auto summary = store->summary(1);
    ASSERT_TRUE(summary.has_value());
    EXPECT_GE(summary->positionsComplete, 20);
    EXPECT_LT(summary->positionsComplete, 150);
  }
  auto resumed = runProgram(dir_, {"resume", "1", "--quiet"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  EXPECT_EQ(resumed.lastOutLine(), "session 1");
  expectFullScurveScan(storedScan(dir_.file("starbench.sqlite"), 1));
}

TEST_F(ProgramTest, SigkillDuringARunThenResumeLosesAtMostThePositionInFlight) {
  Program run(dir_, {"run", campaign("scurve-center-x.toml"), "--json"});
  waitForPositions(run, 30);
  run.signal(SIGKILL);
  auto r = run.wait();
  EXPECT_EQ(r.signal, SIGKILL);
  int reported = 0;
  for (const auto& line : r.outLines())
    reported += line.find("\"position_done\"") != std::string::npos ? 1 : 0;
  {
    auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
    ASSERT_TRUE(store.has_value());
    auto check = store->integrityCheck();
    ASSERT_TRUE(check.has_value());
    EXPECT_EQ(*check, "ok");
    auto summary = store->summary(1);
    ASSERT_TRUE(summary.has_value());
    // Reported done means committed, except for what was still queued to the writer.
    EXPECT_GE(summary->positionsComplete, 1);
    EXPECT_LE(summary->positionsComplete, reported + 1);
  }
  auto resumed = runProgram(dir_, {"resume", "1", "--quiet"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  EXPECT_EQ(resumed.lastOutLine(), "session 1");
  expectFullScurveScan(storedScan(dir_.file("starbench.sqlite"), 1));
  auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
  ASSERT_TRUE(store.has_value());
  EXPECT_EQ(store->integrityCheck().value_or(""), "ok");
}

db::SessionRecord storedSession(const std::filesystem::path& db, db::SessionId id) {
  auto store = db::Store::openReadOnly(db);
  EXPECT_TRUE(store.has_value()) << (store ? "" : store.error().message);
  if (!store) return {};
  auto session = store->session(id);
  EXPECT_TRUE(session.has_value()) << (session ? "" : session.error().message);
  return session ? *session : db::SessionRecord{};
}

TEST_F(ProgramTest, ASignalBeforeAnythingElseStillStoresAnInterruptedSessionAndPrintsItsLine) {
  // Pending at exec: delivered the moment main() installs the handling, before the run starts.
  Program run(dir_, {"run", campaign("scurve-center-x.toml"), "--quiet"}, {SIGTERM});
  auto r = run.wait();
  EXPECT_EQ(r.signal, 0) << "killed by the signal";
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(r.lastOutLine(), "session 1");
  EXPECT_NE(r.err.find("session 1 interrupted: stop requested by the operator"), std::string::npos) << r.err;
  EXPECT_EQ(storedSession(dir_.file("starbench.sqlite"), 1).status, db::SessionStatus::Interrupted);
  auto resumed = runProgram(dir_, {"resume", "1", "--quiet"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  expectFullScurveScan(storedScan(dir_.file("starbench.sqlite"), 1));
}

TEST_F(ProgramTest, TwoSignalsStopNowTheSessionIsInterruptedAndResumable) {
  // Both pending at the start: the second is a stop-now, and still no signal kills the program.
  Program early(dir_, {"run", campaign("scurve-center-x.toml"), "--quiet"}, {SIGINT, SIGTERM});
  auto e = early.wait();
  EXPECT_EQ(e.signal, 0);
  EXPECT_EQ(e.exitCode, 1) << e.err;
  EXPECT_EQ(e.lastOutLine(), "session 1");
  EXPECT_EQ(storedSession(dir_.file("starbench.sqlite"), 1).status, db::SessionStatus::Interrupted);

  // Two signals during the run, after its first position: whichever boundary or frame the
  // runner is at, the session ends interrupted with only whole positions stored.
  Program run(dir_, {"run", campaign("scurve-center-x.toml"), "--json"});
  waitForPositions(run, 1);
  run.signal(SIGINT);
  run.signal(SIGINT);
  auto r = run.wait();
  EXPECT_EQ(r.signal, 0);
  EXPECT_EQ(r.exitCode, 1) << r.err;
  EXPECT_EQ(r.lastOutLine(), R"({"event":"session","session":2})");
  EXPECT_EQ(storedSession(dir_.file("starbench.sqlite"), 2).status, db::SessionStatus::Interrupted);
  const StoredScan partial = storedScan(dir_.file("starbench.sqlite"), 2);
  EXPECT_GE(partial.samples.size(), 1u);
  for (std::size_t count : partial.samples) EXPECT_EQ(count, 20u) << "a half-stored position";
  auto resumed = runProgram(dir_, {"resume", "2", "--quiet"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  EXPECT_EQ(resumed.lastOutLine(), "session 2");
  expectFullScurveScan(storedScan(dir_.file("starbench.sqlite"), 2));
}

TEST_F(ProgramTest, ASecondWriterIsRefusedNamingTheHolderAndTouchesNothing) {
  Program first(dir_, {"run", campaign("scurve-center-x.toml"), "--quiet"}, {SIGTERM});
  ASSERT_EQ(first.wait().exitCode, 1);
  {
    // This test process holds the lease, as a `resume` still running would.
    auto store = db::Store::open(dir_.file("starbench.sqlite"), db::OpenMode::OpenExisting);
    ASSERT_TRUE(store.has_value());
    ASSERT_TRUE(store->claimSession(1).has_value());
    auto second = runProgram(dir_, {"resume", "1", "--quiet"});
    EXPECT_EQ(second.exitCode, 1) << second.err;
    EXPECT_NE(
        second.err.find("session 1 is being written by PID " + std::to_string(::getpid()) + " on host "),
        std::string::npos)
        << second.err;
    EXPECT_EQ(store->summary(1)->positions, 0) << "the refused writer stored something";
    ASSERT_TRUE(store->releaseSession(1).has_value());
  }
  auto resumed = runProgram(dir_, {"resume", "1", "--quiet"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  EXPECT_EQ(storedSession(dir_.file("starbench.sqlite"), 1).status, db::SessionStatus::Completed);
}

TEST_F(ProgramTest, AKilledRunIsListedInterruptedAndItsResumeRecordsTheTakeover) {
  Program run(dir_, {"run", campaign("scurve-center-x.toml"), "--json"});
  waitForPositions(run, 5);
  run.signal(SIGKILL);
  ASSERT_EQ(run.wait().signal, SIGKILL);
  auto list = runProgram(dir_, {"sessions"});
  ASSERT_EQ(list.exitCode, 0) << list.err;
  EXPECT_NE(list.out.find("interrupted"), std::string::npos) << list.out;
  auto show = runProgram(dir_, {"show", "1"});
  ASSERT_EQ(show.exitCode, 0) << show.err;
  EXPECT_NE(show.out.find("session 1: interrupted - stored as running, but its writer (PID " +
                          std::to_string(run.pid()) + " on host "),
            std::string::npos)
      << show.out;
  auto resumed = runProgram(dir_, {"resume", "1", "--quiet"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  EXPECT_NE(resumed.err.find("took over session 1 from its dead writer (PID " + std::to_string(run.pid())),
            std::string::npos)
      << resumed.err;
  auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
  ASSERT_TRUE(store.has_value());
  auto events = store->events(1);
  ASSERT_TRUE(events.has_value());
  EXPECT_EQ(std::count_if(events->begin(), events->end(),
                          [](const db::StoredEvent& e) { return e.event.kind == "lease_takeover"; }),
            1);
}

// A resume refused after it took the lease (here: a --bench file that is not there) gives the
// lease back: the next resume takes the session without a "takeover" of a living process's lease.
TEST_F(ProgramTest, AResumeRefusedAfterTakingTheLeaseGivesItBack) {
  Program first(dir_, {"run", campaign("scurve-center-x.toml"), "--quiet"}, {SIGTERM});
  ASSERT_EQ(first.wait().exitCode, 1);
  auto refused = runProgram(dir_, {"resume", "1", "--bench", dir_.file("missing.toml"), "--quiet"});
  EXPECT_EQ(refused.exitCode, 2) << refused.err;
  auto resumed = runProgram(dir_, {"resume", "1", "--quiet"});
  ASSERT_EQ(resumed.exitCode, 0) << resumed.err;
  EXPECT_EQ(resumed.err.find("took over"), std::string::npos) << resumed.err;
  auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
  ASSERT_TRUE(store.has_value());
  auto events = store->events(1);
  ASSERT_TRUE(events.has_value());
  EXPECT_EQ(std::count_if(events->begin(), events->end(),
                          [](const db::StoredEvent& e) { return e.event.kind == "lease_takeover"; }),
            0);
}

TEST_F(ProgramTest, SessionIdsThatDoNotExistAreNamedWithTheSessionsThereAre) {
  auto empty = runProgram(dir_, {"run", campaign("scurve-center-x.toml"), "--dry-run"});
  ASSERT_EQ(empty.exitCode, 0);
  {
    auto store = db::Store::open(dir_.file("starbench.sqlite"));
    ASSERT_TRUE(store.has_value());
  }
  auto none = runProgram(dir_, {"show", "1"});
  EXPECT_EQ(none.exitCode, 2);
  EXPECT_NE(none.err.find("no session 1: starbench.sqlite has no sessions"), std::string::npos) << none.err;
  Program first(dir_, {"run", campaign("scurve-center-x.toml"), "--quiet"}, {SIGTERM});
  ASSERT_EQ(first.wait().exitCode, 1);
  for (const std::vector<std::string>& args : std::vector<std::vector<std::string>>{
           {"show", "0"}, {"analyse", "99"}, {"resume", "99"}, {"export", "99", "--csv", "out"}}) {
    auto r = runProgram(dir_, args);
    EXPECT_EQ(r.exitCode, 2) << args[0];
    EXPECT_NE(r.err.find("no session " + args[1] + " in starbench.sqlite; the only session is 1"),
              std::string::npos)
        << r.err;
    EXPECT_LT(r.err.size(), 200u) << r.err;
  }
}

TEST_F(ProgramTest, ServedInstrumentsOverTcpAndPtyOnTheFastBench) {
  // Ten positions keep a real-time run to seconds.
  std::string text = readFile(campaign("scurve-center-x.toml"));
  text = replaceOnce(text, "count = 150", "count = 10\nanalyse = false");
  text = replaceOnce(text, "extra_settle_ms = 500", "extra_settle_ms = 50");
  dir_.write("short.toml", text);
  const std::string bench = (sourceDir() / "configs" / "benches" / "fast.toml").string();
  auto r = runProgram(dir_, {"run", "short.toml", "--bench", bench, "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  EXPECT_EQ(r.lastOutLine(), "session 1");
  auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
  ASSERT_TRUE(store.has_value());
  auto summary = store->summary(1);
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->positionsComplete, 10);
  EXPECT_EQ(summary->samples, 200);
  auto session = store->session(1);
  ASSERT_TRUE(session.has_value());
  EXPECT_NE(session->info.turntableIdn.find("TT-2AX-SIM"), std::string::npos);
  EXPECT_NE(session->info.starSimulatorIdn.find("SS-1-SIM"), std::string::npos);
}

}  // namespace
}  // namespace sb::testing

namespace sb::testing {
namespace {

std::string tcpPort(const std::string& simOut, const std::string& instrument) {
  std::istringstream in(simOut);
  for (std::string line; std::getline(in, line);) {
    auto j = nlohmann::json::parse(line, nullptr, false);
    if (j.is_discarded() || j.value("instrument", "") != instrument) continue;
    const auto tcp = j["tcp"].get<std::string>();
    return tcp.substr(tcp.rfind(':') + 1);
  }
  return "";
}

TEST(ProgramSimTest, SimServesCheckMoveAndMonitorConnectAndSigintStopsIt) {
  ASSERT_FALSE(programPath().empty()) << "STARBENCH_EXE must be set (ctest sets it)";
  Workdir dir;
  Program sim(dir, {"sim", "--json", "--turntable-port", "0", "--star-simulator-port", "0", "--sensor-port",
                    "0", "--pty-dir", dir.file("pty").string()});
  std::string out;
  for (int i = 0; i < 500 && std::count(out.begin(), out.end(), '\n') < 3; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    out = sim.stdoutSoFar();
  }
  ASSERT_EQ(std::count(out.begin(), out.end(), '\n'), 3) << out;
  for (const char* name : {"turntable", "star_simulator", "sensor"}) {
    EXPECT_FALSE(tcpPort(out, name).empty()) << name;
    EXPECT_TRUE(std::filesystem::exists(dir.file("pty") / name)) << name;
  }
  dir.write("served.toml",
            "[bench]\nname = \"served\"\n"
            "[turntable]\nkind = \"tcp\"\nhost = \"127.0.0.1\"\nport = " +
                tcpPort(out, "turntable") +
                "\n[star_simulator]\nkind = \"tcp\"\nhost = \"127.0.0.1\"\nport = " +
                tcpPort(out, "star_simulator") +
                "\n[sensor]\nkind = \"tcp\"\nhost = \"127.0.0.1\"\nport = " + tcpPort(out, "sensor") + "\n");
  auto check = runProgram(dir, {"check", "--bench", "served.toml"});
  EXPECT_EQ(check.exitCode, 0) << check.out << check.err;
  EXPECT_NE(check.out.find("TT-2AX-SIM"), std::string::npos) << check.out;
  EXPECT_NE(check.out.find("5 with one star"), std::string::npos) << check.out;
  EXPECT_NE(check.out.find("check: OK"), std::string::npos) << check.out;

  auto move = runProgram(dir, {"move", "outer", "0.5", "--bench", "served.toml"});
  EXPECT_EQ(move.exitCode, 0) << move.err;
  EXPECT_NE(move.out.find("encoder 0.50000 deg"), std::string::npos) << move.out;
  EXPECT_EQ(runProgram(dir, {"move", "sideways", "1", "--bench", "served.toml"}).exitCode, 2);

  auto monitor = runProgram(dir, {"monitor", "--frames", "3", "--bench", "served.toml"});
  EXPECT_EQ(monitor.exitCode, 0) << monitor.err;
  EXPECT_EQ(monitor.outLines().size(), 3u) << monitor.out;  // log lines go to stderr, not stdout
  EXPECT_NE(monitor.out.find("stars 1"), std::string::npos) << monitor.out;

  sim.signal(SIGINT);
  auto stopped = sim.wait();
  EXPECT_EQ(stopped.exitCode, 0) << stopped.err;
}

TEST(ProgramSimTest, AMissingDeviceIsOneClearMessage) {
  ASSERT_FALSE(programPath().empty()) << "STARBENCH_EXE must be set (ctest sets it)";
  Workdir dir;
  dir.write("gone.toml",
            "[bench]\nname = \"gone\"\n[turntable]\nkind = \"serial\"\npath = \"/dev/ttyNOSUCH0\"\n");
  auto r = runProgram(dir, {"check", "--bench", "gone.toml"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.out.find("/dev/ttyNOSUCH0"), std::string::npos) << r.out << r.err;
  EXPECT_NE(r.out.find("check: NOT OK"), std::string::npos) << r.out;
}

}  // namespace
}  // namespace sb::testing
