// End-to-end: `trace = true` in the bench file puts every byte of that link into the log (the
// session log during a run, stderr otherwise), the connect's *IDN? included; a driver name the
// build does not know is a configuration error (exit 2) naming the key, the file and the names.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

#include "bench/program_test_support.h"

namespace sb::testing {
namespace {

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string shortCampaign() {
  std::string text = readFile(sourceDir() / "configs" / "campaigns" / "scurve-center-x.toml");
  const auto replace = [&text](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
  };
  replace("count = 150", "count = 3");
  replace("samples = 20\nrequire", "samples = 3\nrequire");
  replace("hold_deg = 0.0\nsamples = 20", "hold_deg = 0.0\nsamples = 3\nanalyse = false");
  return text;
}

TEST(WireTrace, ARunOnTheEmbeddedBenchTracesTheLinksIntoTheSessionLog) {
  Workdir dir;
  dir.write("short.toml", shortCampaign());
  dir.write("traced.toml",
            "[turntable]\nkind = \"sim\"\ntrace = true\n[star_simulator]\nkind = \"sim\"\n"
            "[sensor]\nkind = \"sim\"\ntrace = true\n");
  const auto r = runProgram(dir, {"run", "short.toml", "--bench", "traced.toml", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  EXPECT_EQ(r.lastOutLine(), "session 1");
  EXPECT_EQ(r.out.find("wire "), std::string::npos) << "the trace never goes to stdout";

  const std::string log = readFile(dir.file("starbench.sqlite.session-1.log"));
  // The connect ran before the session log existed: its lines come first into it, then the rest.
  EXPECT_NE(log.find("wire (the trace written before this log took over: "), std::string::npos) << log;
  EXPECT_NE(log.find("wire turntable +0.000000 s open "), std::string::npos) << log;
  EXPECT_NE(log.find(" s > \"*IDN?\\n\""), std::string::npos) << log;
  EXPECT_NE(log.find(" s < \"StarBench,TT-2AX-SIM"), std::string::npos) << log;
  EXPECT_NE(log.find(" s > \"AX1:POS "), std::string::npos) << log;
  // The sensor's frames in hex; the star simulator is not traced.
  EXPECT_NE(log.find("wire sensor +"), std::string::npos) << log;
  EXPECT_EQ(log.find("wire star_simulator"), std::string::npos) << log;
  EXPECT_NE(log.find("session 1 completed"), std::string::npos) << log;
}

TEST(WireTrace, AServedInstrumentIsTracedOnStderrOutsideARun) {
  Workdir dir;
  dir.write("served.toml",
            "[turntable]\nkind = \"sim\"\ntransport = \"tcp\"\ntrace = true\n"
            "[star_simulator]\nkind = \"sim\"\ntransport = \"pty\"\ntrace = true\n");
  const auto r = runProgram(dir, {"check", "--bench", "served.toml"});
  ASSERT_EQ(r.exitCode, 0) << r.out << r.err;
  EXPECT_NE(r.out.find("check: OK"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("wire "), std::string::npos) << r.out;
  // Real time here: the open line is stamped when the open returned, a moment after time zero.
  EXPECT_TRUE(std::regex_search(r.err, std::regex(R"(wire turntable \+0\.0\d+ s open tcp 127\.0\.0\.1:\d+)")))
      << r.err;
  EXPECT_TRUE(std::regex_search(r.err, std::regex(R"(wire star_simulator \+0\.0\d+ s open serial /)")))
      << r.err;
  EXPECT_NE(r.err.find(" s > \"*IDN?\\n\""), std::string::npos) << r.err;
}

TEST(WireTrace, AnUnknownDriverIsAConfigurationErrorNamingTheKnownOnes) {
  Workdir dir;
  dir.write("acme.toml", "[turntable]\nkind = \"tcp\"\nhost = \"127.0.0.1\"\ndriver = \"acme-9000\"\n");
  const auto r = runProgram(dir, {"check", "--bench", "acme.toml"});
  EXPECT_EQ(r.exitCode, 2) << r.out << r.err;
  EXPECT_NE(
      r.err.find("acme.toml:4: turntable.driver = \"acme-9000\" is not a turntable driver of this build "
                 "(known: \"icd-ascii\", \"skeleton\")"),
      std::string::npos)
      << r.err;
}

}  // namespace
}  // namespace sb::testing
