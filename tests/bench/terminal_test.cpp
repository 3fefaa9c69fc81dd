// End-to-end tests of what the program shows an operator: the progress bar on a real
// pseudo-terminal of a given width, the lines off a terminal, JSON lines throughout with --json,
// the reading commands' JSON, `events`, `--db` before the command, one-line CLI errors, where the
// drivers' messages go, `check`'s status words and the embedded bench's stored text.

#include <arpa/inet.h>
#include <fcntl.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <pty.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <termios.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/program_test_support.h"
#include "db/sha256.h"
#include "db/store.h"

namespace sb::testing {
namespace {

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

// The program on the slave side of a pseudo-terminal `columns` wide: stdout and stderr are the
// terminal, as for an operator. Returns everything it wrote.
struct TerminalRun {
  int exitCode = -1;
  std::string screen;
};

TerminalRun runOnTerminal(const Workdir& dir, const std::vector<std::string>& args, unsigned short columns) {
  TerminalRun result;
  winsize size{};
  size.ws_col = columns;
  size.ws_row = 24;
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, &size);
  if (pid < 0) {
    ADD_FAILURE() << "forkpty failed";
    return result;
  }
  if (pid == 0) {
    if (chdir(dir.path().c_str()) != 0) _exit(127);
    // Raw output: the terminal must not turn "\n" into "\r\n", so what is read is what was written.
    termios mode{};
    if (tcgetattr(STDOUT_FILENO, &mode) == 0) {
      mode.c_oflag &= ~static_cast<tcflag_t>(OPOST);
      tcsetattr(STDOUT_FILENO, TCSANOW, &mode);
    }
    unsetenv("COLUMNS");  // the width comes from the terminal
    const std::string exe = programPath();
    std::vector<char*> argv{const_cast<char*>(exe.c_str())};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(exe.c_str(), argv.data());
    _exit(127);
  }
  // Read until the slave side closes (EIO on Linux), bounded in time.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  char buffer[4096];
  while (std::chrono::steady_clock::now() < deadline) {
    pollfd p{master, POLLIN, 0};
    if (poll(&p, 1, 200) <= 0) continue;
    const ssize_t n = read(master, buffer, sizeof buffer);
    if (n <= 0) break;
    result.screen.append(buffer, static_cast<std::size_t>(n));
  }
  close(master);
  int status = 0;
  waitpid(pid, &status, 0);
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

// What the terminal shows as separate rows: split at "\n" and "\r", the erase-to-end-of-line
// sequence left out.
std::vector<std::string> terminalRows(std::string screen) {
  for (std::size_t at = screen.find("\x1b[K"); at != std::string::npos; at = screen.find("\x1b[K", at)) {
    screen.erase(at, 3);
  }
  std::vector<std::string> rows;
  std::string row;
  for (char c : screen) {
    if (c == '\n' || c == '\r') {
      if (!row.empty()) rows.push_back(row);
      row.clear();
    } else {
      row += c;
    }
  }
  if (!row.empty()) rows.push_back(row);
  return rows;
}

class TerminalTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (programPath().empty() || sourceDir().empty()) {
      GTEST_FAIL() << "STARBENCH_EXE and STARBENCH_SOURCE_DIR must be set (ctest sets them)";
    }
    dir_.write("short.toml", shortCenterXCampaign(12));
  }
  Workdir dir_;
};

TEST_F(TerminalTest, TheProgressBarFitsAnEightyAndAFortyColumnTerminalAndSaysSimulated) {
  for (const unsigned short columns : {static_cast<unsigned short>(80), static_cast<unsigned short>(40)}) {
    const TerminalRun run = runOnTerminal(dir_, {"run", "short.toml", "--db", "t.sqlite"}, columns);
    ASSERT_EQ(run.exitCode, 0) << run.screen;
    int bars = 0;
    for (const auto& row : terminalRows(run.screen)) {
      const bool bar = row.find("/12 pos") != std::string::npos;
      // The last column is never written: some terminals wrap there. At 80 columns nothing the
      // renderer prints wraps; at 40 the bar still does not (a redrawn line that wraps cannot be
      // redrawn in place).
      if (bar || columns == 80) {
        EXPECT_LT(row.size(), columns) << columns << " columns: '" << row << "'";
      }
      if (bar) {
        ++bars;
        if (row.find("ETA") != std::string::npos) {
          EXPECT_NE(row.find("simulated"), std::string::npos) << "a simulated ETA unlabelled: " << row;
        }
        if (row.find("pos/min") != std::string::npos) {
          EXPECT_NE(row.find("simulated"), std::string::npos) << "a simulated rate unlabelled: " << row;
        }
      }
    }
    EXPECT_EQ(bars, 12) << run.screen;
    EXPECT_NE(run.screen.find("12/12 pos"), std::string::npos) << run.screen;
    // On 80 columns there is room for the word, the ETA and the wall time.
    if (columns == 80) {
      EXPECT_NE(run.screen.find("simulated  (wall "), std::string::npos) << run.screen;
      EXPECT_NE(run.screen.find("[#"), std::string::npos) << "no bar: " << run.screen;
    }
  }
}

TEST_F(TerminalTest, OffATerminalOneLineEveryTenPositionsAndTheLastWithTheWallTime) {
  auto r = runProgram(dir_, {"run", "short.toml"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  std::vector<std::string> progress;
  for (const auto& line : r.outLines()) {
    if (line.find("/12 pos") != std::string::npos) progress.push_back(line);
  }
  ASSERT_EQ(progress.size(), 2u) << r.out;
  EXPECT_EQ(progress[0].rfind("  10/12 pos", 0), 0u) << progress[0];
  EXPECT_EQ(progress[1].rfind("  12/12 pos", 0), 0u) << progress[1];
  for (const auto& line : progress) {
    EXPECT_NE(line.find("pos/min, ETA "), std::string::npos) << line;
    EXPECT_NE(line.find(" simulated  (wall "), std::string::npos) << line;
    EXPECT_EQ(line.find('\r'), std::string::npos) << line;
  }
  EXPECT_NE(r.out.find("elapsed "), std::string::npos);
  EXPECT_NE(r.out.find("elapsed 23.9 s simulated (wall "), std::string::npos) << r.out;
  EXPECT_EQ(r.lastOutLine(), "session 1");
}

TEST_F(TerminalTest, JsonIsJsonLinesThroughoutTheDryRunAndTheClosingLineIncluded) {
  auto dry = runProgram(dir_, {"run", "short.toml", "--dry-run", "--json"});
  ASSERT_EQ(dry.exitCode, 0) << dry.err;
  ASSERT_EQ(dry.outLines().size(), 1u) << dry.out;
  const auto plan = nlohmann::json::parse(dry.out);
  EXPECT_EQ(plan["event"], "plan");
  EXPECT_EQ(plan["positions_total"], 12);
  EXPECT_EQ(plan["samples_total"], 60);
  ASSERT_EQ(plan["sequences"].size(), 1u);
  EXPECT_EQ(plan["sequences"][0]["name"], "center-x");
  EXPECT_EQ(plan["sequences"][0]["positions"], 12);
  EXPECT_GT(plan["estimated_s"].get<double>(), 0.0);
  EXPECT_FALSE(std::filesystem::exists(dir_.file("starbench.sqlite"))) << "a dry run stored something";

  auto run = runProgram(dir_, {"run", "short.toml", "--json"});
  ASSERT_EQ(run.exitCode, 0) << run.err;
  for (const auto& line : run.outLines()) {
    ASSERT_TRUE(nlohmann::json::accept(line)) << "not JSON: " << line;
    const auto j = nlohmann::json::parse(line);
    // Rounded as docs/runner.md says: the fraction to 4 decimals, times to the millisecond.
    if (j.contains("fraction")) {
      const double f = j["fraction"].get<double>();
      EXPECT_EQ(nlohmann::json(std::round(f * 1e4) / 1e4).dump(), j["fraction"].dump()) << line;
      EXPECT_LE(j["fraction"].dump().size(), 6u) << line;
    }
  }
  EXPECT_EQ(run.lastOutLine(), R"({"event":"session","session":1})");
}

TEST_F(TerminalTest, SessionsShowAndEventsTakeJsonAndEventsListsTheFaults) {
  dir_.write("faulty.toml", R"([bench]
name = "faulty"

[sensor]
kind = "sim"

[sensor.faults]
star_lost_probability = 0.3
)");
  ASSERT_EQ(runProgram(dir_, {"run", "short.toml", "--bench", "faulty.toml", "--quiet"}).exitCode, 0);

  auto sessions = runProgram(dir_, {"sessions", "--json"});
  ASSERT_EQ(sessions.exitCode, 0) << sessions.err;
  ASSERT_EQ(sessions.outLines().size(), 1u) << sessions.out;
  const auto listed = nlohmann::json::parse(sessions.out);
  EXPECT_EQ(listed["session"], 1);
  EXPECT_EQ(listed["status"], "completed");
  EXPECT_EQ(listed["positions_complete"], 12);
  EXPECT_EQ(listed["bench_file"], "faulty.toml");

  auto show = runProgram(dir_, {"show", "1", "--json"});
  ASSERT_EQ(show.exitCode, 0) << show.err;
  const auto shown = nlohmann::json::parse(show.out);
  EXPECT_EQ(shown["session"], 1);
  EXPECT_EQ(shown["counts"]["positions_complete"], 12);
  ASSERT_EQ(shown["sequences"].size(), 1u);
  EXPECT_EQ(shown["sequences"][0]["name"], "center-x");
  const auto eventCount = shown["counts"]["events"].get<int>();
  // 30 % of some 60 exposures lost: never none with the fixed seed.
  ASSERT_GT(eventCount, 0);

  auto events = runProgram(dir_, {"events", "1", "--json"});
  ASSERT_EQ(events.exitCode, 0) << events.err;
  ASSERT_EQ(static_cast<int>(events.outLines().size()), eventCount) << events.out;
  bool noStar = false;
  for (const auto& line : events.outLines()) {
    const auto e = nlohmann::json::parse(line);
    EXPECT_TRUE(e.contains("kind") && e.contains("device") && e.contains("action") && e.contains("message"));
    if (e["kind"] == "no_star" && e["device"] == "sensor") {
      noStar = true;
      EXPECT_TRUE(e["sequence"].is_number()) << line;
      EXPECT_TRUE(e["position"].is_number()) << line;
    }
  }
  EXPECT_TRUE(noStar) << events.out;
  auto text = runProgram(dir_, {"events", "1"});
  ASSERT_EQ(text.exitCode, 0) << text.err;
  EXPECT_EQ(static_cast<int>(text.outLines().size()), eventCount) << text.out;
  EXPECT_NE(text.out.find("no_star"), std::string::npos) << text.out;

  auto missing = runProgram(dir_, {"events", "7"});
  EXPECT_EQ(missing.exitCode, 2);
  EXPECT_EQ(missing.err.rfind("starbench events: no session 7", 0), 0u) << missing.err;
}

TEST_F(TerminalTest, DbIsTakenBeforeTheCommandAndCliErrorsAreOneLine) {
  ASSERT_EQ(runProgram(dir_, {"--db", "other.sqlite", "run", "short.toml", "--quiet"}).exitCode, 0);
  EXPECT_TRUE(std::filesystem::exists(dir_.file("other.sqlite")));
  EXPECT_FALSE(std::filesystem::exists(dir_.file("starbench.sqlite")));
  auto listed = runProgram(dir_, {"--db", "other.sqlite", "sessions", "--json"});
  ASSERT_EQ(listed.exitCode, 0) << listed.err;
  EXPECT_EQ(listed.outLines().size(), 1u);

  const std::vector<std::vector<std::string>> bad = {
      {"run", "short.toml", "--bogus"},
      {"sessions", "extra"},
      {"model", "scurve", "--nope"},
      {"--db", "a.sqlite", "model", "crlb", "--signal", "100"},
      {"--db", "a.sqlite", "sessions", "--db", "b.sqlite"},
      {"frobnicate"},
  };
  for (const auto& args : bad) {
    auto r = runProgram(dir_, args);
    EXPECT_EQ(r.exitCode, 2) << args.front();
    const auto lines = splitLines(r.err);
    ASSERT_EQ(lines.size(), 1u) << r.err;
    EXPECT_EQ(lines[0].rfind("starbench", 0), 0u) << lines[0];
    EXPECT_NE(lines[0].find(": "), std::string::npos) << lines[0];
    EXPECT_TRUE(r.out.empty()) << r.out;
  }
  auto r = runProgram(dir_, {"model", "scurve", "--nope"});
  EXPECT_EQ(r.err.rfind("starbench model scurve: ", 0), 0u) << r.err;
}

TEST_F(TerminalTest, DriverMessagesGoToTheSessionLogAndToStderrOnlyWithVerbose) {
  auto quiet = runProgram(dir_, {"run", "short.toml", "--quiet"});
  ASSERT_EQ(quiet.exitCode, 0) << quiet.err;
  EXPECT_EQ(quiet.err.find("connected on"), std::string::npos) << quiet.err;
  const std::string log = readFile(dir_.file("starbench.sqlite.session-1.log"));
  EXPECT_NE(log.find("turntable: connected on"), std::string::npos) << log;
  EXPECT_NE(log.find("star simulator: connected on"), std::string::npos) << log;

  auto verbose = runProgram(dir_, {"-v", "run", "short.toml", "--quiet"});
  ASSERT_EQ(verbose.exitCode, 0) << verbose.err;
  EXPECT_NE(verbose.err.find("turntable: connected on"), std::string::npos) << verbose.err;
  EXPECT_EQ(verbose.out.find("connected on"), std::string::npos) << "chatter on stdout";
  auto after = runProgram(dir_, {"check", "--verbose"});
  EXPECT_NE(after.err.find("turntable: connected on"), std::string::npos) << after.err;
  auto silent = runProgram(dir_, {"check"});
  EXPECT_EQ(silent.err.find("connected on"), std::string::npos) << silent.err;
}

TEST_F(TerminalTest, CheckNamesTheStatusBitsInWords) {
  auto r = runProgram(dir_, {"check"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  // Connecting enables both axes; the lamp is off until check lights it.
  EXPECT_NE(r.out.find("outer at 0.00000 deg, status 0x01 (enabled)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("inner at 0.00000 deg, status 0x01 (enabled)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("status 0x00 (lamp off)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("sensor: 5 star lists"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  status 0x00 (ok)"), std::string::npos) << r.out;
}

TEST_F(TerminalTest, TheEmbeddedBenchIsStoredAsItsEffectiveConfigurationWithItsHash) {
  ASSERT_EQ(runProgram(dir_, {"run", "short.toml", "--quiet"}).exitCode, 0);
  auto store = db::Store::openReadOnly(dir_.file("starbench.sqlite"));
  ASSERT_TRUE(store.has_value());
  auto session = store->session(1);
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->info.benchFileName, "(embedded simulated bench)");
  EXPECT_NE(session->info.benchText.find("[turntable"), std::string::npos) << session->info.benchText;
  EXPECT_NE(session->info.benchText.find("[sensor"), std::string::npos);
  // Not the SHA-256 of the empty string.
  EXPECT_NE(session->benchSha256, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(session->benchSha256, db::sha256Hex(session->info.benchText));
  // `show` reads it back without the legacy note.
  auto show = runProgram(dir_, {"show", "1"});
  ASSERT_EQ(show.exitCode, 0) << show.err;
  EXPECT_EQ(show.out.find("legacy"), std::string::npos) << show.out;
}

// A TCP port free a moment ago (bound to 0, then released): for a bench file that names a port.
int freePort() {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t length = sizeof address;
  int port = 0;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address) == 0 &&
      ::getsockname(fd, reinterpret_cast<sockaddr*>(&address), &length) == 0) {
    port = ntohs(address.sin_port);
  }
  ::close(fd);
  return port;
}

TEST_F(TerminalTest, TheServedBenchHonoursTheBenchFilesPortAndPtyLink) {
  const int port = freePort();
  ASSERT_GT(port, 0);
  const std::string link = dir_.file("links").string() + "/the-sensor";
  dir_.write("served.toml",
             "[bench]\nname = \"served\"\n[turntable]\nkind = \"sim\"\ntransport = \"tcp\"\nport = " +
                 std::to_string(port) + "\n[sensor]\nkind = \"sim\"\ntransport = \"pty\"\npty_link = \"" +
                 link + "\"\n");
  auto check = runProgram(dir_, {"check", "--bench", "served.toml"});
  ASSERT_EQ(check.exitCode, 0) << check.err << check.out;
  EXPECT_NE(check.out.find("turntable: served, tcp 127.0.0.1:" + std::to_string(port)), std::string::npos)
      << check.out;
  EXPECT_NE(check.out.find("sensor: served, pty " + link), std::string::npos) << check.out;
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(link))) << "the link outlived the run";
}

TEST(SimStablePtyTest, SimsDefaultPtyLinksHaveTheSameNameAtEveryStartAndOneServerHoldsThem) {
  ASSERT_FALSE(programPath().empty()) << "STARBENCH_EXE must be set (ctest sets it)";
  Workdir dir;
  const std::filesystem::path place =
      std::filesystem::temp_directory_path() / ("starbench-sim-" + std::to_string(::geteuid()));
  for (int start = 0; start < 2; ++start) {
    Program sim(
        dir, {"sim", "--json", "--turntable-port", "0", "--star-simulator-port", "0", "--sensor-port", "0"});
    std::string out;
    for (int i = 0; i < 500 && std::count(out.begin(), out.end(), '\n') < 3; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      out = sim.stdoutSoFar();
    }
    if (std::count(out.begin(), out.end(), '\n') < 3) {
      sim.signal(SIGINT);
      const auto r = sim.wait();
      if (r.err.find("another `starbench sim`") != std::string::npos)
        GTEST_SKIP() << "a sim of this user is running";
      FAIL() << r.err << out;
    }
    for (const char* name : {"turntable", "star_simulator", "sensor"}) {
      EXPECT_NE(out.find((place / name).string()), std::string::npos) << out;
      EXPECT_TRUE(std::filesystem::is_symlink(place / name)) << name;
    }
    if (start == 1) {
      auto second = runProgram(
          dir, {"sim", "--turntable-port", "0", "--star-simulator-port", "0", "--sensor-port", "0"});
      EXPECT_EQ(second.exitCode, 1);
      EXPECT_EQ(splitLines(second.err).size(), 1u) << second.err;
      EXPECT_NE(second.err.find("another `starbench sim` of this user serves its ptys at " + place.string()),
                std::string::npos)
          << second.err;
    }
    sim.signal(SIGINT);
    EXPECT_EQ(sim.wait().exitCode, 0);
    EXPECT_FALSE(std::filesystem::exists(std::filesystem::symlink_status(place / "turntable")));
  }
}

}  // namespace
}  // namespace sb::testing
