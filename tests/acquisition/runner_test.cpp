// The runner on the fake bench (tests/support/fake_instruments.h) on simulated time: the full
// S-curve campaign, the discard rule, progress events and their JSON lines.

#include "acquisition/runner.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "acquisition/config_test_support.h"
#include "db/store.h"
#include "devices/sensor_link_receiver.h"
#include "devices/sim/loopback_transport.h"
#include "devices/sim/sim_bench.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/star_simulator_driver.h"
#include "devices/turntable_driver.h"
#include "support/fake_instruments.h"
#include "support/runner_fixture.h"

namespace sb::acq {
namespace {

using sb::testing::FakeBench;
using sb::testing::RecordingProgress;
using namespace std::chrono_literals;

class RunnerTest : public ::testing::Test {
 protected:
  RunnerTest() : store_(sb::testing::openStore(dir_.file("store.sqlite"))) {}

  Result<RunOutcome> run(const Plan& plan, RunnerOptions options = {}) {
    CampaignRunner runner(plan, bench_, sb::testing::instrumentsOf(fake_), store_, progress_, stop_, options);
    return runner.run(sb::testing::testSessionInfo());
  }

  // Every stored sample of the single sequence, by position ordinal.
  std::vector<db::PositionSummary> positions(db::SessionId session) {
    auto seqs = store_.sequences(session);
    EXPECT_TRUE(seqs.has_value());
    std::vector<db::PositionSummary> all;
    for (const auto& s : *seqs) all.insert(all.end(), s.positions.begin(), s.positions.end());
    return all;
  }

  sb::testing::RunnerTempDir dir_;
  db::Store store_;
  BenchConfig bench_ = defaultBenchConfig();
  FakeBench fake_;
  RecordingProgress progress_;
  std::atomic<bool> stop_{false};
};

TEST_F(RunnerTest, FullSCurveCampaignStores150PositionsOf20Samples) {
  auto campaign = loadCampaignConfig(testing::configsDir() / "campaigns" / "scurve-center-x.toml", bench_);
  ASSERT_TRUE(campaign.has_value()) << campaign.error().describe();
  auto plan = expandPlan(*campaign, bench_);
  ASSERT_TRUE(plan.has_value());
  ASSERT_EQ(plan->positionCount(), 150);

  auto outcome = run(*plan);
  ASSERT_TRUE(outcome.has_value()) << outcome.error().describe();
  EXPECT_EQ(outcome->status, db::SessionStatus::Completed) << outcome->reason;
  EXPECT_EQ(outcome->positionsStored, 150);
  EXPECT_EQ(outcome->samplesStored, 3000);

  auto summary = store_.summary(outcome->session);
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->session.status, db::SessionStatus::Completed);
  EXPECT_EQ(summary->positionsComplete, 150);
  EXPECT_EQ(summary->samples, 3000);

  const auto stored = positions(outcome->session);
  ASSERT_EQ(stored.size(), 150u);
  for (std::size_t i = 0; i < stored.size(); ++i) {
    const auto& p = stored[i].position.record;
    EXPECT_EQ(p.ordinal, static_cast<std::int64_t>(i));
    EXPECT_EQ(stored[i].stats.count, 20u);
    EXPECT_EQ(p.attempts, 1);
    EXPECT_EQ(p.commandedInnerDeg, 0.0);
    if (i > 0) {
      EXPECT_NEAR(p.commandedOuterDeg - stored[i - 1].position.record.commandedOuterDeg, 0.0004, 1e-12);
    }
    // The star seen where the commanded angle puts it: nothing taken while moving.
    EXPECT_NEAR(stored[i].stats.meanXPx, 511.5 + p.commandedOuterDeg * sb::testing::kPxPerDeg, 1e-4);
    EXPECT_EQ(stored[i].stats.stdXPx, 0.0) << "a smeared (moving) frame was stored at position " << i;
  }
  EXPECT_DOUBLE_EQ(stored.front().position.record.commandedOuterDeg, 0.0);
  EXPECT_NEAR(stored.back().position.record.commandedOuterDeg, 149 * 0.0004, 1e-12);

  // From below: one detour to -0.01 before the first position, then one step per position.
  const auto& moves = fake_.turntable.moves();
  ASSERT_EQ(moves.size(), 151u);
  ASSERT_TRUE(moves[0].outerDeg.has_value());
  EXPECT_DOUBLE_EQ(*moves[0].outerDeg, -0.01);
  for (std::size_t i = 1; i < moves.size(); ++i) {
    ASSERT_TRUE(moves[i].outerDeg.has_value());
    EXPECT_GT(*moves[i].outerDeg, *moves[i - 1].outerDeg);
  }

  // Set up at the start, left as the campaign says.
  EXPECT_FALSE(fake_.starSimulator.lampOn());
  EXPECT_EQ(progress_.positions.size(), 150u);
  ASSERT_EQ(progress_.finished.size(), 1u);
  EXPECT_EQ(progress_.finished[0].progress.positionsDone, 150);
  EXPECT_EQ(progress_.finished[0].progress.samplesDone, 3000);
  EXPECT_EQ(progress_.finished[0].progress.eta.count(), 0.0);
  EXPECT_TRUE(progress_.faults.empty());
}

TEST_F(RunnerTest, FramesWhoseExposureBeganBeforeSettleAreDiscarded) {
  // No extra settle, so the exposure in progress at the settle instant is read and must go.
  Plan plan = sb::testing::planFromText(sb::testing::scurveCampaignText(5, 10), bench_);
  plan.campaign.settling.extraSettle = 0ms;
  plan.campaign.settling.waitStarStable = false;
  fake_.turntable.moveOverhead = 0ms;   // settled at the end of travel: frames straddle it
  fake_.turntable.rateDegPerS = 0.004;  // a 0.0004 deg step takes 100 ms

  auto outcome = run(plan);
  ASSERT_TRUE(outcome.has_value());
  EXPECT_EQ(outcome->status, db::SessionStatus::Completed);
  EXPECT_GT(outcome->framesDiscardedEarly, 0);
  for (const auto& p : positions(outcome->session)) {
    EXPECT_EQ(p.stats.count, 10u);
    EXPECT_NEAR(p.stats.meanXPx, 511.5 + p.position.record.commandedOuterDeg * sb::testing::kPxPerDeg, 1e-4);
    auto samples = store_.samples(p.position.id);
    ASSERT_TRUE(samples.has_value());
    const auto settled = p.position.record.startedHostNs + p.position.record.settleTimeNs;
    for (const auto& s : *samples) {
      // Sensor clock = host + offset: the exposure start on the host's time line.
      const auto startNs = (static_cast<std::int64_t>(s.sensorTimeUs - fake_.sensor.sensorOffsetUs) -
                            static_cast<std::int64_t>(s.exposureUs / 2)) *
                           1000;
      EXPECT_GE(startNs, settled) << "frame " << s.frameCounter;
    }
  }
}

TEST_F(RunnerTest, WithoutTheDiscardRuleAMovingFrameIsStored) {
  // The control for the test above: the same set-up with the rule off stores smeared frames.
  Plan plan = sb::testing::planFromText(sb::testing::scurveCampaignText(5, 10), bench_);
  plan.campaign.settling.extraSettle = 0ms;
  plan.campaign.settling.waitStarStable = false;
  plan.campaign.settling.discardEarlyExposures = false;
  fake_.turntable.moveOverhead = 0ms;
  fake_.turntable.rateDegPerS = 0.004;
  auto outcome = run(plan);
  ASSERT_TRUE(outcome.has_value());
  double worst = 0.0;
  for (const auto& p : positions(outcome->session)) worst = std::max(worst, p.stats.stdXPx);
  EXPECT_GT(worst, 0.1);
}

TEST_F(RunnerTest, BeforeTheClockEstimateIsValidTheFallbackIsConservative) {
  Plan plan = sb::testing::planFromText(sb::testing::scurveCampaignText(5, 10), bench_);
  plan.campaign.settling.extraSettle = 0ms;
  plan.campaign.settling.waitStarStable = false;
  fake_.turntable.moveOverhead = 0ms;
  fake_.turntable.rateDegPerS = 0.004;
  fake_.sensor.estimateValidAfter = 1'000'000;  // never valid
  auto outcome = run(plan);
  ASSERT_TRUE(outcome.has_value());
  EXPECT_EQ(outcome->status, db::SessionStatus::Completed);
  for (const auto& p : positions(outcome->session)) {
    EXPECT_EQ(p.stats.count, 10u);
    EXPECT_EQ(p.stats.stdXPx, 0.0);
  }
}

// The same campaign end to end on the simulated bench: SimBench + the simulated sensor, each behind
// a LoopbackTransport, through the real drivers and codecs, on a SimulatedClock.
TEST(RunnerOnSimulatedBench, FullSCurveCampaignThroughTheRealDrivers) {
  namespace sim = devices::sim;
  const BenchConfig bench = defaultBenchConfig();
  auto campaign = loadCampaignConfig(testing::configsDir() / "campaigns" / "scurve-center-x.toml", bench);
  ASSERT_TRUE(campaign.has_value()) << campaign.error().describe();
  auto plan = expandPlan(*campaign, bench);
  ASSERT_TRUE(plan.has_value());

  devices::SimulatedClock clock;
  sim::SimBench simBench(sim::SimBenchSettings{}, clock);
  auto sensor = sim::SimulatedSensor::create(sim::SensorSimParams{}, sim::SimulatedSensorOptions{}, simBench,
                                             clock.now());
  ASSERT_TRUE(sensor.has_value()) << sensor.error().describe();
  sim::SimulatedInstrument& sensorInstrument = simBench.attachSensor(std::move(*sensor));
  devices::TurntableDriver turntable(
      std::make_unique<sim::LoopbackTransport>(simBench.turntable(), clock, "turntable"), clock);
  devices::StarSimulatorDriver starSimulator(
      std::make_unique<sim::LoopbackTransport>(simBench.starSimulator(), clock, "star_simulator"), clock);
  devices::SensorLinkReceiver link(
      std::make_unique<sim::LoopbackTransport>(sensorInstrument, clock, "sensor"), clock);

  sb::testing::RunnerTempDir dir;
  db::Store store = sb::testing::openStore(dir.file("sim.sqlite"));
  RecordingProgress progress;
  std::atomic<bool> stop{false};
  CampaignRunner runner(*plan, bench, Instruments{turntable, starSimulator, link, clock}, store, progress,
                        stop);
  auto outcome = runner.run(sb::testing::testSessionInfo());
  ASSERT_TRUE(outcome.has_value()) << outcome.error().describe();
  ASSERT_EQ(outcome->status, db::SessionStatus::Completed) << outcome->reason;
  EXPECT_EQ(outcome->positionsStored, 150);
  EXPECT_EQ(outcome->samplesStored, 3000);

  auto seqs = store.sequences(outcome->session);
  ASSERT_TRUE(seqs.has_value());
  ASSERT_EQ(seqs->size(), 1u);
  const auto& stored = seqs->front().positions;
  ASSERT_EQ(stored.size(), 150u);
  for (std::size_t i = 0; i < stored.size(); ++i) {
    EXPECT_EQ(stored[i].stats.count, 20u);
    const auto& p = stored[i].position.record;
    if (i > 0) {
      EXPECT_NEAR(p.commandedOuterDeg - stored[i - 1].position.record.commandedOuterDeg, 0.0004, 1e-12);
    }
    ASSERT_TRUE(p.readbackOuterDeg.has_value());
    EXPECT_EQ(p.starStatusBits.value_or(0) & 3, 3);  // lamp on, output stable
  }
  // 149 steps of 0.0004 deg at ~51 px/deg: the star walks ~3 px along +x, and no sample was
  // taken while the frame was still moving (the spread at a position stays at the noise level).
  const double walkPx = stored.back().stats.meanXPx - stored.front().stats.meanXPx;
  EXPECT_NEAR(walkPx, 149 * 0.0004 * 51.2, 0.3);
  for (const auto& p : stored) EXPECT_LT(p.stats.stdXPx, 0.05);
  EXPECT_GT(outcome->framesDiscardedEarly, 0);
}

TEST(ExposureStart, FromTheClockEstimateWhenValid) {
  devices::StarList list;
  list.exposureMidUs = 1'070'000;
  list.exposureUs = 140'000;
  devices::SensorClockEstimate e;
  e.offsetNs = -1'000'000'000.0;  // host = sensor - 1 s
  e.valid = true;
  const auto start = exposureStartHost(list, devices::Nanos{999'000'000}, e, 5ms);
  EXPECT_EQ(start, devices::Nanos{0});  // (1.07 s - 0.07 s) - 1 s
}

TEST(ExposureStart, FromTheArrivalMinusExposureAndLatencyBoundOtherwise) {
  devices::StarList list;
  list.exposureMidUs = 123;
  list.exposureUs = 140'000;
  devices::SensorClockEstimate e;  // not valid
  const auto start = exposureStartHost(list, devices::Nanos{1'000'000'000}, e, 5ms);
  EXPECT_EQ(start, devices::Nanos{1'000'000'000 - 140'000'000 - 5'000'000});
}

TEST(RejectionReason, NamesWhyAFrameIsNotASample) {
  ValidationPolicy policy;
  devices::StarList list;
  EXPECT_EQ(rejectionReason(list, policy), Rejection::NoStar);
  list.stars.push_back(devices::StarRecord{100.0, 100.0, 5000, 180, 9, 0});
  EXPECT_EQ(rejectionReason(list, policy), std::nullopt);
  list.stars.push_back(devices::StarRecord{112.0, 93.0, 900, 40, 6, 0});
  EXPECT_EQ(rejectionReason(list, policy), Rejection::MultipleStars);
  policy.requireSingleStar = false;
  EXPECT_EQ(rejectionReason(list, policy), std::nullopt);
  list.stars.pop_back();
  list.stars[0].flags = devices::star_flags::kSaturated;
  EXPECT_EQ(rejectionReason(list, policy), Rejection::Saturated);
  list.stars[0].flags = devices::star_flags::kBlended;
  EXPECT_EQ(rejectionReason(list, policy), Rejection::FlaggedStar);
  list.stars[0].flags = devices::star_flags::kTouchesWindowEdge;
  EXPECT_EQ(rejectionReason(list, policy), Rejection::FlaggedStar);
  list.stars[0].flags = 0;
  list.status = devices::sensor_status::kStrayLight;
  EXPECT_EQ(rejectionReason(list, policy), Rejection::SensorStatus);
  policy.rejectFlagged = false;
  EXPECT_EQ(rejectionReason(list, policy), std::nullopt);
}

TEST(RejectionReason, IsStoredByItsName) {
  for (const Rejection r : {Rejection::FlaggedStar, Rejection::MultipleStars, Rejection::NoStar,
                            Rejection::Saturated, Rejection::SensorStatus}) {
    EXPECT_EQ(rejectionFromString(toString(r)), r);
  }
  EXPECT_EQ(toString(Rejection::NoStar), "no_star");
  EXPECT_EQ(toString(Rejection::FlaggedStar), "flagged_star");
  EXPECT_EQ(rejectionFromString("no star"), std::nullopt);
}

TEST_F(RunnerTest, WindowsAndHealthFramesAreStoredWithTheirPosition) {
  Plan plan = sb::testing::planFromText(sb::testing::scurveCampaignText(3, 10), bench_);
  fake_.sensor.windows = true;
  auto outcome = run(plan);
  ASSERT_TRUE(outcome.has_value());
  auto summary = store_.summary(outcome->session);
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->rawWindows, 30);  // one per accepted sample
  EXPECT_GT(summary->healthFrames, 0);
  EXPECT_GE(summary->linkCounterSnapshots, 3);  // one per position and one at the end
  EXPECT_GE(summary->clockEstimates, 3);
  for (const auto& p : positions(outcome->session)) {
    auto windows = store_.windows(p.position.id);
    auto samples = store_.samples(p.position.id);
    ASSERT_TRUE(windows.has_value() && samples.has_value());
    ASSERT_EQ(windows->size(), samples->size());
    for (std::size_t i = 0; i < windows->size(); ++i)
      EXPECT_EQ((*windows)[i].frameCounter, (*samples)[i].frameCounter);
  }
}

TEST_F(RunnerTest, JsonLinesFollowTheDocumentedSchema) {
  Plan plan = sb::testing::planFromText(sb::testing::scurveCampaignText(3, 5), bench_);
  std::ostringstream out;
  JsonLinesProgress json(out);
  CampaignRunner runner(plan, bench_, sb::testing::instrumentsOf(fake_), store_, json, stop_);
  auto outcome = runner.run(sb::testing::testSessionInfo());
  ASSERT_TRUE(outcome.has_value());

  std::istringstream in(out.str());
  std::vector<nlohmann::json> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(lines.size(), 1u + 1u + 3u + 1u);
  EXPECT_EQ(lines[0]["event"], "session_started");
  EXPECT_EQ(lines[0]["positions_total"], 3);
  EXPECT_EQ(lines[0]["resumed"], false);
  EXPECT_GT(lines[0]["estimated_s"].get<double>(), 0.0);
  EXPECT_EQ(lines[1]["event"], "sequence_started");
  EXPECT_EQ(lines[1]["name"], "center-x");
  for (int i = 0; i < 3; ++i) {
    const auto& p = lines[2 + i];
    EXPECT_EQ(p["event"], "position_done");
    EXPECT_EQ(p["position"], i);
    EXPECT_EQ(p["role"], "measurement");
    EXPECT_EQ(p["samples"], 5);
    EXPECT_EQ(p["attempts"], 1);
    EXPECT_EQ(p["positions_done"], i + 1);
    for (const char* key : {"outer_deg", "inner_deg", "rejected", "discarded_early", "settle_s",
                            "samples_done", "samples_total", "frames_rejected", "faults", "fraction",
                            "elapsed_s", "positions_per_min", "eta_s"}) {
      EXPECT_TRUE(p.contains(key)) << key;
    }
  }
  EXPECT_EQ(lines.back()["event"], "session_finished");
  EXPECT_EQ(lines.back()["status"], "completed");
  EXPECT_EQ(lines.back()["samples_done"], 15);
}

TEST(JsonLines, AFaultLineNamesKindDeviceAndAction) {
  FaultReported f;
  f.kind = "timeout";
  f.device = "turntable";
  f.message = "no reply";
  f.action = db::EventAction::Retried;
  f.sequence = 0;
  f.position = 7;
  const auto j = nlohmann::json::parse(toJsonLine(f));
  EXPECT_EQ(j["event"], "fault");
  EXPECT_EQ(j["kind"], "timeout");
  EXPECT_EQ(j["device"], "turntable");
  EXPECT_EQ(j["action"], "retried");
  EXPECT_EQ(j["position"], 7);
  FaultReported setup;
  const auto k = nlohmann::json::parse(toJsonLine(setup));
  EXPECT_TRUE(k["sequence"].is_null());
}

TEST(ProgressTracker, EtaFollowsThePlanThenTheObservedPace) {
  // 10 positions estimated at 100 s: 10 s each.
  ProgressTracker t(10, 200, Seconds{100.0});
  t.start(Seconds{50.0}, 0, 0);
  EXPECT_DOUBLE_EQ(t.snapshot(Seconds{50.0}).eta.count(), 100.0);
  // Five positions at an observed 20 s each: full weight on the pace, 5 left at 20 s.
  for (int i = 0; i < 5; ++i) t.positionDone(20, 1, 1);
  const auto s = t.snapshot(Seconds{150.0});
  EXPECT_EQ(s.positionsDone, 5);
  EXPECT_EQ(s.samplesDone, 100);
  EXPECT_EQ(s.framesRejected, 5);
  EXPECT_DOUBLE_EQ(s.positionsPerMinute, 3.0);
  EXPECT_DOUBLE_EQ(s.eta.count(), 100.0);
  EXPECT_DOUBLE_EQ(s.fraction(), 0.5);
  // One position observed at 40 s: weight 1/5 between the plan's 10 s and 40 s = 16 s.
  ProgressTracker u(10, 200, Seconds{100.0});
  u.start(Seconds{0.0}, 2, 40);
  u.positionDone(20, 0, 0);
  EXPECT_EQ(u.snapshot(Seconds{40.0}).positionsDone, 3);
  EXPECT_NEAR(u.snapshot(Seconds{40.0}).eta.count(), 7 * 16.0, 1e-9);
}

TEST(RunnerOptions, RefuseNonsense) {
  RunnerOptions o;
  EXPECT_TRUE(o.validate().has_value());
  o.stopPollInterval = 0ms;
  ASSERT_FALSE(o.validate().has_value());
  EXPECT_NE(o.validate().error().message.find("stopPollInterval"), std::string::npos);
}

}  // namespace
}  // namespace sb::acq
