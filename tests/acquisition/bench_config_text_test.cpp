// The effective bench configuration written as TOML reads back equal: for the default, for every
// committed bench file, and for a configuration with every field away from its default.

#include "acquisition/bench_config_text.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "acquisition/bench_config.h"
#include "config_test_support.h"
#include "devices/skeleton_turntable_driver.h"

namespace sb::acq {
namespace {

void expectRoundTrip(const BenchConfig& cfg, const std::string& what) {
  const std::string text = benchConfigToToml(cfg);
  const auto back = parseBenchConfig(text, what + " (serialised)");
  ASSERT_TRUE(back) << what << ": " << back.error().message << "\n" << text;
  EXPECT_EQ(*back, cfg) << what << "\n" << text;
  EXPECT_EQ(benchConfigToToml(*back), text) << what;
}

TEST(BenchConfigText, DefaultRoundTrips) {
  expectRoundTrip(defaultBenchConfig(), "default");
}

TEST(BenchConfigText, EveryCommittedBenchFileRoundTrips) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(testing::configsDir() / "benches")) {
    if (entry.path().extension() != ".toml") continue;
    const auto cfg = loadBenchConfig(entry.path());
    ASSERT_TRUE(cfg) << cfg.error().message;
    expectRoundTrip(*cfg, entry.path().filename().string());
    ++files;
  }
  EXPECT_GE(files, 3);
}

// Every field moved off its default (within its range), so a field the serialiser forgets reads
// back as the default and the comparison fails. The sizes below change when a field is added:
// serialise it, move it here, then update them.
BenchConfig everyFieldChanged() {
  BenchConfig c;
  c.name = "perturbed \"bench\"\\ é";
  c.seed = 987654321;
  c.archive = ArchiveConfig{"postgresql://starbench@db.lab/archive?sslmode=require", ArchivePush::Position};
  auto& t = c.turntable;
  t.link.connectTimeout = std::chrono::milliseconds{1234};
  t.link.trace = true;
  t.replyTimeout = std::chrono::milliseconds{77};
  t.resetTimeout = std::chrono::milliseconds{3001};
  t.retries = 5;
  t.outer = AxisConfig{-1, {-20.5, 30.25}, {}};
  t.outer.profile.rateDegPerS = 7.5;
  t.outer.profile.accelDegPerS2 = 33.3;
  t.outer.profile.windowDeg = 0.0007;
  t.outer.profile.dwell = std::chrono::milliseconds{123};
  t.inner = AxisConfig{-1, {-45.0, 44.0}, {}};
  t.inner.profile.rateDegPerS = 1.0 / 3.0;
  t.sim = TurntableSim{false, -1.5, 1.25, -0.1, 0.2, 0.3, std::chrono::milliseconds(250), 4.5};
  auto& tf = t.faults;
  tf.link.delayProbability = 0.125;
  tf.link.delay = std::chrono::milliseconds{222};
  tf.link.dropUnitProbability = 0.01;
  tf.link.linkDropProbability = 1e-5;
  tf.link.linkDropDuration = std::chrono::milliseconds{900};
  tf.link.dropByteProbability = 0.002;
  tf.link.garbleByteProbability = 0.003;
  tf.link.delayUnits = {3, 9};
  tf.link.dropUnits = {4};
  tf.link.dropBytes = {10, 11};
  tf.link.garbleBytes = {12};
  tf.link.linkDrops = {{std::chrono::milliseconds{100}, std::chrono::milliseconds{50}}};
  tf.followingErrorAxis = devices::Axis::Inner;
  tf.followingErrorAt = {std::chrono::milliseconds{5000}};
  auto& s = c.starSimulator;
  s.link.simTransport = SimTransport::Pty;
  s.link.ptyLink = "/tmp/ss-link";
  s.link.trace = true;
  s.replyTimeout = std::chrono::milliseconds{300};
  s.retries = 1;
  s.sim = StarSimulatorSim{std::chrono::milliseconds{150}, std::chrono::milliseconds{20}, 0.04, 0.003};
  s.faults.link.delayUnits = {1};
  s.faults.lampFailureAt = {std::chrono::milliseconds{60000}};
  s.faults.overTemperatureAt = {std::chrono::milliseconds{70000}, std::chrono::milliseconds{80000}};
  auto& n = c.sensor;
  n.link.simTransport = SimTransport::Tcp;
  n.link.tcp.port = 6200;
  n.model = "MODEL-X";
  n.serialNumber = "SN-42";
  n.frameRateHz = 12.5;
  n.exposure = std::chrono::microseconds{33333};
  n.frameTimeout = std::chrono::milliseconds{2500};
  auto& o = n.sim.optics;
  o = analysis::SensorOptics{12.0, 2048,           7.4, 1023.25, 1020.75, 0.1, -0.2,
                             0.3,  {0.01, -0.002}, 0.5, -0.25,   55.0,    0.9};
  n.sim.pixel = devices::sim::SensorPixelParams{0.45, analysis::SensitiveArea::LShape, 0.6, 0.55, true};
  n.sim.preset = devices::sim::SensorPreset::Ideal;
  n.sim.designMagnitude = 3.25;
  n.sim.map = devices::sim::SensorPixelMapParams{0.021, 0.031, -0.011, 0.015, 0.02, 0.07, 2e-4, 0.6, 77};
  n.sim.field = devices::sim::SensorFieldOpticsParams{3.5, 0.05, -0.05, 0.12, -0.3, 0.5, 0.07, -0.15};
  n.sim.photometry = SensorPhotometry{500, 900, 0.6, 0.2, 1.5, 3.1, 80000.0, 12};
  n.sim.noise = SensorNoise{false, 0.5, 0.7, 3.0};
  n.sim.onBoard = SensorOnBoard{3.5, 7, 4.5};
  n.sim.clockDriftPpm = -35.5;
  n.sim.windowOutput = true;
  n.sim.windowSidePx = 9;
  n.sim.centroidMode = devices::sim::CentroidMode::Truth;
  n.sim.truthNoisePx = 0.015;
  auto& f = n.faults;
  f.link.garbleSyncProbability = 0.004;
  f.link.garbleLengthProbability = 0.005;
  f.starLostProbability = 0.006;
  f.starLostDuring = {{std::chrono::milliseconds{1000}, std::chrono::milliseconds{2000}}};
  f.spuriousStarProbability = 0.007;
  f.spuriousStarDxPx = -3.5;
  f.spuriousStarDyPx = 20.0;
  f.spuriousStarMagnitude = 6.5;
  f.droppedFrameProbability = 0.008;
  f.droppedFramesDuring = {{std::chrono::milliseconds{3000}, std::chrono::milliseconds{3500}}};
  c.clock = ClockKind::Steady;  // served instruments: real time
  return c;
}

TEST(BenchConfigText, EveryFieldRoundTrips) {
  const BenchConfig c = everyFieldChanged();
  ASSERT_NE(c, defaultBenchConfig());
  expectRoundTrip(c, "every field changed");
}

TEST(BenchConfigText, RealLinksRoundTripWithoutSimulationTables) {
  BenchConfig c = defaultBenchConfig();
  c.turntable.link.kind = LinkKind::Serial;
  c.turntable.link.serial.path = "usb-serial:FT4TT2AX";
  c.turntable.link.serial.baud = 57600;
  // A driver other than the ICD's needs a real link (the simulated turntable speaks the ICD only).
  c.turntable.driver = std::string(devices::kSkeletonTurntableDriver);
  c.starSimulator.link.kind = LinkKind::Tcp;
  c.starSimulator.link.tcp.host = "bench-ss.local";
  c.starSimulator.link.tcp.port = 7000;
  c.sensor.link.kind = LinkKind::Parport;
  c.sensor.link.parportDevice = "/dev/parport1";
  c.clock = ClockKind::Steady;
  expectRoundTrip(c, "real links");
}

TEST(BenchConfigText, ARealSensorsDataSheetRoundTrips) {
  BenchConfig c = defaultBenchConfig();
  c.sensor.link.kind = LinkKind::Tcp;
  c.sensor.link.tcp.host = "sensor-bridge";
  c.clock = ClockKind::Steady;
  expectRoundTrip(c, "real sensor without a data sheet");
  // Every field off its default.
  c.sensor.photometry =
      SensorDataSheet{79.0703125, 15.8, 0.45, analysis::SensitiveArea::LShape, 0.8, 0.02, 9};
  expectRoundTrip(c, "real sensor's data sheet");
  EXPECT_NE(benchConfigToToml(c).find("[sensor.photometry]\ngain_e_per_grey = 79.0703125\n"),
            std::string::npos);
}

TEST(BenchConfigText, AReplayedBenchRoundTrips) {
  BenchConfig c;
  for (LinkConfig* link : {&c.turntable.link, &c.starSimulator.link, &c.sensor.link}) {
    link->kind = LinkKind::Replay;
    link->replayStore = "/data/bench.sqlite";
    link->replaySession = 12;
  }
  expectRoundTrip(c, "replayed bench");
}

// A field added to a config struct changes its size (sizes of GCC 12 on x86-64, the project's
// compiler): the serialiser and everyFieldChanged() (or, for a real sensor's data sheet,
// ARealSensorsDataSheetRoundTrips) must learn it before these are updated.
TEST(BenchConfigText, ConfigStructsHaveTheFieldsTheSerialiserKnows) {
  EXPECT_EQ(sizeof(LinkConfig), 208u);
  EXPECT_EQ(sizeof(LinkFaults), 192u);
  EXPECT_EQ(sizeof(AxisConfig), 56u);
  EXPECT_EQ(sizeof(TurntableSim), 64u);
  EXPECT_EQ(sizeof(TurntableConfig), 664u);
  EXPECT_EQ(sizeof(StarSimulatorConfig), 528u);
  EXPECT_EQ(sizeof(analysis::SensorOptics), 112u);
  EXPECT_EQ(sizeof(devices::sim::SensorPixelParams), 40u);
  EXPECT_EQ(sizeof(SensorSim), 464u);  // + field.focalPlaneTiltAtEdge
  EXPECT_EQ(sizeof(SensorDataSheet), 56u);
  EXPECT_EQ(sizeof(SensorConfig), 1112u);
  EXPECT_EQ(sizeof(ArchiveConfig), 40u);
  EXPECT_EQ(sizeof(BenchConfig), 2392u);
}

}  // namespace
}  // namespace sb::acq
