// Through the program: a plan that puts the star off the detector is refused at validation (exit
// 2, one message); on the simulated bench with a ringing payload (seeded), adaptive settling gives
// the field-centre S-curve and random error of a long fixed settle, a short fixed settle does not;
// the session log keeps to a line per sequence at info, and adds a line per position with
// `--log-level debug`.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <set>
#include <string>

#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

using ::testing::HasSubstr;

constexpr const char* kOffTheDetector = R"toml(
[campaign]
name = "edge"
[[procedure]]
type = "scurve_field"
name = "field-x"
axis = "outer"
field_outer_deg = [0.0, -10.0]
field_inner_deg = 0.0
start_deg = 0.0
step_deg = 0.0004
count = 150
samples = 3
)toml";

TEST(PlanOpticsProgram, OuterMinusTenOnTheTwentyDegreeFieldIsRefusedBeforeAnythingMoves) {
  Workdir dir;
  dir.write("edge.toml", kOffTheDetector);
  for (const bool dryRun : {true, false}) {
    std::vector<std::string> args{"run", "edge.toml"};
    if (dryRun) args.push_back("--dry-run");
    const auto r = runProgram(dir, args);
    EXPECT_EQ(r.exitCode, 2) << r.out << r.err;
    EXPECT_THAT(r.err,
                HasSubstr("procedure \"field-x\" (sequence \"field-x@-10deg\") position 0 (outer -10 deg"));
    EXPECT_THAT(r.err, HasSubstr("at inner 0 deg the outer axis keeps it on the detector only within -9.9"));
  }
  EXPECT_FALSE(std::filesystem::exists(dir.file("starbench.sqlite")));
}

TEST(PlanOpticsProgram, DryRunShowsTheFieldCoverageAndBothSettlingModes) {
  Workdir dir;
  std::string ok = kOffTheDetector;
  ok.replace(ok.find("-10.0"), 5, "8.0");
  dir.write("ok.toml", ok);
  const auto r = runProgram(dir, {"run", "ok.toml", "--dry-run"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("Field coverage (usable image centres x 3 .. 1020 px"));
  EXPECT_THAT(r.out, HasSubstr("  field-x: 300 positions, x "));
  EXPECT_THAT(r.out, HasSubstr("outer 0 .. 8.0596 deg, inner 0 .. 0 deg"));
  EXPECT_THAT(r.out, HasSubstr("Settling modes: fixed (+500 ms) "));
}

// The field-centre S-curve of the paper, 20 samples a position, on the embedded simulated bench
// whose payload rings after every move (0.2 px at the image for its 50 deg/s^2, 300 ms decay).
std::string scurveCampaign(const std::string& settling) {
  return "[campaign]\nname = \"centre\"\n[settling]\n" + settling +
         "[[procedure]]\ntype = \"scurve\"\nname = \"centre-x\"\naxis = \"outer\"\nstart_deg = 0.0\n"
         "step_deg = 0.0004\ncount = 150\nsamples = 20\napproach = \"positive\"\n";
}
constexpr const char* kRingingBench =
    "[bench]\nseed = 11\n[turntable]\nkind = \"sim\"\n[turntable.sim]\nvibration_arcsec_per_deg_s2 = 0.28\n"
    "vibration_tau_ms = 300\nvibration_hz = 3.0\n[sensor]\nkind = \"sim\"\n";

struct Measured {
  double amplitudePx = 0.0, amplitudeSePx = 0.0, phaseRad = 0.0, phaseSeRad = 0.0;
  double randomErrorPx = 0.0;  // mean over the positions of the samples' std (x)
  double wallS = 0.0;          // first position's start to the last one's end, simulated time
  int capped = 0;
  std::size_t decisions = 0;
  std::uintmax_t logBytes = 0;
  std::string log;
  std::vector<std::string> leadEvents;  // the settle_lead events' messages, in order
};

Measured measure(const std::string& settling) {
  Workdir dir;
  dir.write("c.toml", scurveCampaign(settling));
  dir.write("b.toml", kRingingBench);
  Measured m;
  const auto run = runProgram(dir, {"run", "c.toml", "--bench", "b.toml"});
  EXPECT_EQ(run.exitCode, 0) << run.err;
  const auto analysed = runProgram(dir, {"analyse", "1", "--json"});
  EXPECT_EQ(analysed.exitCode, 0) << analysed.err;
  if (analysed.exitCode != 0 || analysed.outLines().empty()) return m;
  const auto json = nlohmann::json::parse(analysed.outLines().front(), nullptr, false);
  if (json.is_discarded() || json["sequences"].empty()) {
    ADD_FAILURE() << analysed.out;
    return m;
  }
  const auto& s = json["sequences"][0];
  m.amplitudePx = s["amplitude_px"].get<double>();
  m.amplitudeSePx = s["amplitude_se_px"].get<double>();
  m.phaseRad = s["phase_rad"].get<double>();
  m.phaseSeRad = s["phase_se_rad"].get<double>();
  auto store = db::Store::openReadOnly(dir.file("starbench.sqlite"));
  if (!store) {
    ADD_FAILURE() << store.error().message;
    return m;
  }
  const auto sequences = store->sequences(1);
  if (!sequences || sequences->empty()) {
    ADD_FAILURE() << "no sequence stored";
    return m;
  }
  double sum = 0.0;
  const auto& positions = sequences->front().positions;
  for (const auto& p : positions) sum += p.stats.stdXPx;
  m.randomErrorPx = sum / static_cast<double>(positions.size());
  m.wallS = static_cast<double>(positions.back().position.record.finishedHostNs -
                                positions.front().position.record.startedHostNs) *
            1e-9;
  const auto decisions = store->settleDecisions(1);
  EXPECT_TRUE(decisions) << decisions.error().message;
  if (decisions) {
    m.decisions = decisions->size();
    for (const auto& [id, d] : *decisions) m.capped += d.outcome == db::SettleOutcome::Capped ? 1 : 0;
  }
  const auto events = store->events(1);
  EXPECT_TRUE(events) << events.error().message;
  if (events) {
    for (const auto& e : *events)
      if (e.event.kind == "settle_lead") m.leadEvents.push_back(e.event.message);
  }
  const auto logPath = dir.file("starbench.sqlite.session-1.log");
  m.logBytes = std::filesystem::file_size(logPath);
  std::ifstream in(logPath);
  m.log.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  return m;
}

// A short adaptive centre scan of `count` positions x `samples` on the ringing bench, its
// [settling] given `extra` keys; the store it leaves, open for reading.
Result<db::Store> shortAdaptiveScan(Workdir& dir, const std::string& extra, int count, int samples) {
  dir.write("c.toml", "[campaign]\nname = \"short\"\n[settling]\nmode = \"adaptive\"\n" + extra +
                          "[[procedure]]\ntype = \"scurve\"\nname = \"centre-x\"\naxis = \"outer\"\n"
                          "start_deg = 0.0\nstep_deg = 0.0004\ncount = " +
                          std::to_string(count) + "\nsamples = " + std::to_string(samples) +
                          "\napproach = \"positive\"\nanalyse = false\n");
  dir.write("b.toml", kRingingBench);
  const auto run = runProgram(dir, {"run", "c.toml", "--bench", "b.toml"});
  if (run.exitCode != 0) return fail(Errc::Io, "starbench run: " + run.err);
  return db::Store::openReadOnly(dir.file("starbench.sqlite"));
}

TEST(AdaptiveSettlingProgram, PositionsOfThreeSamplesStillTeachTheNoise) {
  // The noise is learnt from the later half of a position's samples, or from all of them when
  // there are fewer than 4: a 3-sample campaign must not wait its cap at every position.
  Workdir dir;
  auto store = shortAdaptiveScan(dir, "", 12, 3);
  ASSERT_TRUE(store) << store.error().message;
  const auto decisions = store->settleDecisions(1);
  ASSERT_TRUE(decisions) << decisions.error().message;
  ASSERT_EQ(decisions->size(), 12u);
  int withoutEstimate = 0;
  for (const auto& [id, d] : *decisions)
    withoutEstimate += d.outcome == db::SettleOutcome::NoNoiseEstimate ? 1 : 0;
  EXPECT_EQ(withoutEstimate, 1);  // only the run's first position
}

TEST(AdaptiveSettlingProgram, ACappedPositionKeepsItsWarningInTheStore) {
  // 200 ms is shorter than the test's own 6 frames at 5 Hz: every position with a noise estimate
  // is measured at the cap, each with its settle_capped warning linked to it.
  Workdir dir;
  auto store = shortAdaptiveScan(dir, "max_settle_ms = 200\n", 6, 3);
  ASSERT_TRUE(store) << store.error().message;
  const auto decisions = store->settleDecisions(1);
  ASSERT_TRUE(decisions) << decisions.error().message;
  std::set<db::PositionId> capped;
  for (const auto& [id, d] : *decisions)
    if (d.outcome == db::SettleOutcome::Capped) capped.insert(id);
  EXPECT_EQ(capped.size(), 5u);  // all but the first, which has no noise estimate yet
  const auto events = store->events(1);
  ASSERT_TRUE(events) << events.error().message;
  std::set<db::PositionId> warned;
  for (const auto& e : *events) {
    if (e.event.kind != "settle_capped") continue;
    ASSERT_TRUE(e.positionId);
    EXPECT_EQ(e.event.severity, db::Severity::Warning);
    EXPECT_THAT(e.event.message, HasSubstr("the centroid had not settled after 200 ms"));
    warned.insert(*e.positionId);
  }
  EXPECT_EQ(warned, capped);
}

TEST(AdaptiveSettlingProgram, SameScurveAndRandomErrorAsALongFixedSettleAShortOneDoesNot) {
  const Measured longFixed = measure("extra_settle_ms = 2000\n");
  const Measured shortFixed = measure("extra_settle_ms = 0\n");
  const Measured adaptive = measure("mode = \"adaptive\"\n");
  const auto report = [&](const Measured& m) {
    return ::testing::Message() << "A " << m.amplitudePx << " +- " << m.amplitudeSePx << ", phi "
                                << m.phaseRad << " +- " << m.phaseSeRad << ", random " << m.randomErrorPx
                                << ", wall " << m.wallS << " s, capped " << m.capped;
  };
  SCOPED_TRACE(::testing::Message() << "long: " << report(longFixed) << "\nshort: " << report(shortFixed)
                                    << "\nadaptive: " << report(adaptive));
  // Within two standard errors of the long settle's fit (the two runs' noise is not the same draw).
  EXPECT_LE(std::fabs(adaptive.amplitudePx - longFixed.amplitudePx), 2.0 * longFixed.amplitudeSePx);
  EXPECT_LE(std::fabs(adaptive.phaseRad - longFixed.phaseRad), 2.0 * longFixed.phaseSeRad);
  // This bench's ringing (300 ms, 0.2 px) outlasts the test's 2W frames: their tail was in the
  // first samples (9 % more random error, 0.00425 against 0.00390 px, before the runner looked at
  // the frames after a pass). Now the frames that still ring are found and skipped: 0.00401 px
  // here, +1.0 % on the mean of 6 bench seeds; the difference of two runs' random errors has a
  // standard error of about 1.8 %.
  EXPECT_NEAR(adaptive.randomErrorPx, longFixed.randomErrorPx, 0.04 * longFixed.randomErrorPx);
  // The short settle samples the ringing: its random error or its fit leaves the long one's.
  const bool fitOff =
      std::fabs(shortFixed.amplitudePx - longFixed.amplitudePx) > 3.0 * longFixed.amplitudeSePx ||
      std::fabs(shortFixed.phaseRad - longFixed.phaseRad) > 3.0 * longFixed.phaseSeRad;
  EXPECT_TRUE(fitOff || shortFixed.randomErrorPx > 1.5 * longFixed.randomErrorPx);
  // Adaptive decides every position, and takes far less time than the long settle.
  EXPECT_EQ(adaptive.decisions, 150u);
  EXPECT_EQ(longFixed.decisions, 0u);
  EXPECT_LT(adaptive.wallS, 0.88 * longFixed.wallS);  // measured: 759 s against 930 s at 5 Hz
  // Where the samples start is a stored event at the run's first position and at each change,
  // and a line of the log at info.
  ASSERT_GE(adaptive.leadEvents.size(), 2u);
  EXPECT_EQ(adaptive.leadEvents.front(),
            "centre-x position 0: the run has learnt nothing yet of the frames after a passing settle test: "
            "from the first position that passes, its samples start 0 frame(s) after the test's first");
  EXPECT_THAT(adaptive.leadEvents[1],
              ::testing::MatchesRegex("centre-x position [0-9]+: samples now start 1 frame\\(s\\) after a "
                                      "passing settle test's first \\(were 0\\): frame 0 after a pass is off "
                                      "its position's final mean by [0-9.]+ x the noise variance over [0-9]+ "
                                      "positions \\(limit [0-9.]+; [0-9.]+ without the largest offset, limit "
                                      "[0-9.]+\\)"));
  EXPECT_THAT(adaptive.log, HasSubstr("samples now start 1 frame(s) after a passing settle test's first"));
  // The session log at info: the start, the sequence, its summary and the end, no line per position.
  EXPECT_THAT(shortFixed.log,
              HasSubstr("sequence 0 'centre-x' summary: 150 positions measured this run, 3000 samples"));
  EXPECT_THAT(shortFixed.log, ::testing::Not(HasSubstr("position 149 (measurement)")));
  EXPECT_LT(shortFixed.logBytes, 2000u) << shortFixed.log;
}

std::string readFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(SessionLogLevelProgram, DebugAddsALinePerPositionInfoKeepsToTheSequence) {
  Workdir dir;
  dir.write(
      "c.toml",
      "[campaign]\nname = \"short\"\n[settling]\nextra_settle_ms = 0\n[[procedure]]\ntype = "
      "\"random_positions\"\nname = \"few\"\ncount = 3\nseed = 1\nouter_min_deg = -1.0\nouter_max_deg = "
      "1.0\ninner_min_deg = -1.0\ninner_max_deg = 1.0\nsamples = 2\n");
  const auto info = runProgram(dir, {"run", "c.toml", "--db", "info.sqlite", "--quiet"});
  ASSERT_EQ(info.exitCode, 0) << info.err;
  const auto debug =
      runProgram(dir, {"run", "c.toml", "--db", "debug.sqlite", "--quiet", "--log-level", "debug"});
  ASSERT_EQ(debug.exitCode, 0) << debug.err;
  const std::string infoLog = readFile(dir.file("info.sqlite.session-1.log"));
  const std::string debugLog = readFile(dir.file("debug.sqlite.session-1.log"));
  EXPECT_THAT(infoLog, HasSubstr("sequence 0 'few' summary: 3 positions measured this run"));
  EXPECT_THAT(infoLog, ::testing::Not(HasSubstr("position 2 (measurement)")));
  EXPECT_THAT(debugLog, HasSubstr("sequence 0 'few' summary: 3 positions measured this run"));
  for (const char* line :
       {"position 0 (measurement)", "position 1 (measurement)", "position 2 (measurement)"})
    EXPECT_THAT(debugLog, HasSubstr(line)) << debugLog;

  const auto bad = runProgram(dir, {"run", "c.toml", "--db", "bad.sqlite", "--log-level", "trace"});
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_THAT(bad.err, HasSubstr("--log-level"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("bad.sqlite")));
}

}  // namespace
}  // namespace sb::testing
