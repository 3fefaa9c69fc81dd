#include "acquisition/bench_config.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "config_test_support.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;

TEST(BenchConfig, DefaultIsTheSimulatedInProcessBenchOnSimulatedTime) {
  const BenchConfig cfg = defaultBenchConfig();
  EXPECT_EQ(cfg, BenchConfig{});
  EXPECT_TRUE(cfg.allInProcess());
  EXPECT_EQ(cfg.clock, ClockKind::Simulated);
  // The ICD's defaults and the paper's Table 1 (but for the calibrated spot below).
  EXPECT_EQ(cfg.turntable.link.serial.baud, 115200);
  EXPECT_EQ(cfg.starSimulator.link.serial.baud, 9600);
  EXPECT_EQ(cfg.sensor.link.serial.baud, 921600);
  EXPECT_EQ(cfg.turntable.link.tcp.port, 5025);
  EXPECT_EQ(cfg.starSimulator.link.tcp.port, 5026);
  EXPECT_EQ(cfg.sensor.link.tcp.port, 6100);
  EXPECT_EQ(cfg.turntable.outer.limits.minDeg, -180.0);
  EXPECT_EQ(cfg.turntable.inner.limits.maxDeg, 90.0);
  EXPECT_EQ(cfg.sensor.sim.optics.detectorPx, 1024);
  // The lab preset, calibrated to the paper's measured figures, not Table 1 (docs/simulated-sensor.md).
  EXPECT_EQ(cfg.sensor.sim.preset, devices::sim::SensorPreset::Lab);
  EXPECT_EQ(cfg.sensor.sim.pixel.sigmaPx, 0.325);
  EXPECT_EQ(cfg.sensor.sim.pixel.area, analysis::SensitiveArea::LShape);
  EXPECT_EQ(cfg.sensor.sim.pixel.fillFactor, 0.8);
  EXPECT_EQ(cfg.sensor.sim.onBoard.thresholdGrey, 2.0);
  EXPECT_EQ(cfg.sensor.exposure, std::chrono::milliseconds(140));
  EXPECT_EQ(cfg.starSimulator.sim.settle, std::chrono::milliseconds(2000));
}

TEST(BenchConfig, SimTomlEqualsTheEmbeddedDefault) {
  const auto cfg = loadBenchConfig(testing::configsDir() / "benches" / "sim.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  EXPECT_EQ(*cfg, defaultBenchConfig());
}

TEST(BenchConfig, FastBenchServesTheSimulatedInstrumentsInRealTime) {
  const auto cfg = loadBenchConfig(testing::configsDir() / "benches" / "fast.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  EXPECT_EQ(cfg->clock, ClockKind::Steady);
  EXPECT_FALSE(cfg->allInProcess());
  EXPECT_EQ(cfg->turntable.link.kind, LinkKind::Sim);
  EXPECT_EQ(cfg->turntable.link.simTransport, SimTransport::Tcp);
  EXPECT_EQ(cfg->turntable.link.tcp.port, 0);
  EXPECT_EQ(cfg->starSimulator.link.simTransport, SimTransport::Pty);
  EXPECT_EQ(cfg->sensor.link.simTransport, SimTransport::Tcp);
  EXPECT_EQ(cfg->sensor.frameRateHz, 50.0);
  EXPECT_EQ(cfg->sensor.exposure, std::chrono::milliseconds(10));
  EXPECT_EQ(cfg->turntable.outer.profile.dwell, std::chrono::milliseconds(20));
  EXPECT_EQ(cfg->turntable.inner.profile.rateDegPerS, 50.0);
  EXPECT_EQ(cfg->starSimulator.sim.settle, std::chrono::milliseconds(100));
}

TEST(BenchConfig, LabBenchUsesRealLinks) {
  const auto cfg = loadBenchConfig(testing::configsDir() / "benches" / "lab.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  EXPECT_EQ(cfg->clock, ClockKind::Steady);
  EXPECT_EQ(cfg->turntable.link.kind, LinkKind::Serial);
  EXPECT_EQ(cfg->turntable.link.serial.path, "usb-serial:FT4TT2AX");
  EXPECT_EQ(cfg->turntable.link.serial.baud, 115200);
  EXPECT_EQ(cfg->starSimulator.link.kind, LinkKind::Serial);
  EXPECT_EQ(cfg->starSimulator.link.serial.path, "/dev/ttyS0");
  EXPECT_EQ(cfg->starSimulator.link.serial.baud, 9600);
  EXPECT_EQ(cfg->sensor.link.kind, LinkKind::Parport);
  EXPECT_EQ(cfg->sensor.link.parportDevice, "/dev/parport0");
  EXPECT_EQ(cfg->sensor.serialNumber, "EM-2013-004");
  EXPECT_EQ(cfg->turntable.inner.sign, -1);
}

TEST(BenchConfig, EmptyFileIsTheDefault) {
  const auto cfg = parseBenchConfig("", "empty.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  EXPECT_EQ(*cfg, defaultBenchConfig());
}

TEST(BenchConfig, LinkDefaultsComeFromTheIcds) {
  const auto cfg = parseBenchConfig(R"(
[turntable]
kind = "tcp"
host = "192.168.1.20"
[star_simulator]
kind = "serial"
path = "/dev/ttyUSB1"
[sensor]
kind = "serial"
path = "usb-serial:A9XK31"
)",
                                    "b.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  EXPECT_EQ(cfg->turntable.link.tcp.host, "192.168.1.20");
  EXPECT_EQ(cfg->turntable.link.tcp.port, 5025);
  EXPECT_EQ(cfg->starSimulator.link.serial.baud, 9600);
  EXPECT_EQ(cfg->sensor.link.serial.baud, 921600);
  EXPECT_EQ(cfg->clock, ClockKind::Steady);  // not all in-process: simulated time is not possible
}

TEST(BenchConfig, ReadsFaultInjection) {
  const auto cfg = parseBenchConfig(R"(
[sensor]
kind = "sim"
[sensor.faults]
drop_probability = 0.01
garble_byte_probability = 0.001
link_drops = [[5000, 800], [9000, 100]]
star_lost_during_ms = [[1000, 2000]]
spurious_star_probability = 0.5
[turntable]
kind = "sim"
[turntable.faults]
no_reply_units = [3]
)",
                                    "f.toml");
  ASSERT_FALSE(cfg);  // no_reply_units is not a key: the typo must not pass
  EXPECT_THAT(cfg.error().message, HasSubstr("f.toml:13: unknown key turntable.faults.no_reply_units"));

  const auto ok = parseBenchConfig(R"(
[sensor]
kind = "sim"
[sensor.faults]
drop_probability = 0.01
link_drops = [[5000, 800], [9000, 100]]
star_lost_during_ms = [[1000, 2000]]
[turntable]
kind = "sim"
[turntable.faults]
drop_units = [3, 7]
following_error_axis = "inner"
following_error_at_ms = [12000]
)",
                                   "f.toml");
  ASSERT_TRUE(ok) << ok.error().describe();
  EXPECT_TRUE(ok->sensor.faults.any());
  EXPECT_EQ(ok->sensor.faults.link.dropUnitProbability, 0.01);
  ASSERT_EQ(ok->sensor.faults.link.linkDrops.size(), 2u);
  EXPECT_EQ(ok->sensor.faults.link.linkDrops[1].at, std::chrono::milliseconds(9000));
  EXPECT_EQ(ok->sensor.faults.link.linkDrops[1].duration, std::chrono::milliseconds(100));
  ASSERT_EQ(ok->sensor.faults.starLostDuring.size(), 1u);
  EXPECT_EQ(ok->sensor.faults.starLostDuring[0].to, std::chrono::milliseconds(2000));
  EXPECT_EQ(ok->turntable.faults.link.dropUnits, (std::vector<std::uint64_t>{3, 7}));
  EXPECT_EQ(ok->turntable.faults.followingErrorAxis, devices::Axis::Inner);
  EXPECT_FALSE(ok->starSimulator.faults.any());
}

TEST(BenchConfig, ReadsTheKnownAnswerCentroidModeAndPassesItToTheSimulatedSensor) {
  EXPECT_EQ(defaultBenchConfig().sensor.sim.centroidMode, devices::sim::CentroidMode::Rendered);
  EXPECT_EQ(sensorSimParams(defaultBenchConfig(), 1).onBoard.centroidMode,
            devices::sim::CentroidMode::Rendered);
  // The preset sets the physics' defaults; the test mode, like the window output, survives it.
  const auto cfg = parseBenchConfig(
      "[turntable]\nkind = \"sim\"\n[turntable.sim]\nangle_error = false\n[sensor]\nkind = \"sim\"\n"
      "[sensor.sim]\ncentroid_mode = \"truth\"\ntruth_noise_px = 0.01\npreset = \"ideal\"\n",
      "k.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  EXPECT_FALSE(cfg->turntable.sim.angleErrorEnabled);
  EXPECT_EQ(cfg->sensor.sim.preset, devices::sim::SensorPreset::Ideal);
  EXPECT_EQ(cfg->sensor.sim.centroidMode, devices::sim::CentroidMode::Truth);
  EXPECT_EQ(cfg->sensor.sim.truthNoisePx, 0.01);
  const auto params = sensorSimParams(*cfg, 7);
  EXPECT_EQ(params.onBoard.centroidMode, devices::sim::CentroidMode::Truth);
  EXPECT_EQ(params.onBoard.truthNoisePx, 0.01);
  EXPECT_TRUE(params.validate());
}

TEST(BenchConfig, ReadsARealSensorsDataSheetForTheCramerRaoBound) {
  EXPECT_FALSE(defaultBenchConfig().sensor.photometry.has_value());
  const auto full = parseBenchConfig(
      "[sensor]\nkind = \"parport\"\n[sensor.photometry]\ngain_e_per_grey = 79.07\nread_noise_e = 15.8\n"
      "sigma_px = 0.5\nsensitive_area = \"right\"\nfill_factor = 0.8\nbackground_mean_grey = 0.02\n"
      "centroid_window_px = 7\n",
      "lab.toml");
  ASSERT_TRUE(full) << full.error().describe();
  ASSERT_TRUE(full->sensor.photometry.has_value());
  EXPECT_EQ(*full->sensor.photometry,
            (SensorDataSheet{79.07, 15.8, 0.5, analysis::SensitiveArea::Right, 0.8, 0.02, 7}));
  // The three figures alone: the whole pixel, no background, the ICD's 5 x 5 window.
  const auto three = parseBenchConfig(
      "[sensor]\nkind = \"tcp\"\nhost = \"bridge\"\n[sensor.photometry]\ngain_e_per_grey = 2\n"
      "read_noise_e = 0\nsigma_px = 1\n",
      "lab.toml");
  ASSERT_TRUE(three) << three.error().describe();
  EXPECT_EQ(*three->sensor.photometry,
            (SensorDataSheet{2.0, 0.0, 1.0, analysis::SensitiveArea::Full, 1.0, 0.0, 5}));
  // A real sensor without the table has none.
  const auto none = parseBenchConfig("[sensor]\nkind = \"tcp\"\nhost = \"bridge\"\n", "lab.toml");
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->sensor.photometry.has_value());
}

struct BadBench {
  const char* name;
  const char* text;
  std::vector<std::string> expected;  // each a substring of the error message
};

class BadBenchFile : public ::testing::TestWithParam<BadBench> {};

TEST_P(BadBenchFile, IsRefusedWithFileLineAndKey) {
  const BadBench& bad = GetParam();
  const auto cfg = parseBenchConfig(bad.text, "bench.toml");
  ASSERT_FALSE(cfg) << bad.name;
  EXPECT_EQ(cfg.error().code, Errc::Config);
  for (const auto& want : bad.expected) EXPECT_THAT(cfg.error().message, HasSubstr(want)) << bad.name;
}

// The first line of every text is line 1 (no leading newline).
const BadBench kBadBenches[] = {
    {"frame rate too high",
     "[sensor]\nkind = \"sim\"\nframe_rate_hz = 60\n",
     {"bench.toml:3: sensor.frame_rate_hz = 60 is outside 1 .. 50 Hz"}},
    {"frame rate too low",
     "[sensor]\nkind = \"sim\"\nframe_rate_hz = 0.5\n",
     {"bench.toml:3: sensor.frame_rate_hz = 0.5 is outside 1 .. 50 Hz"}},
    {"exposure longer than the frame period",
     "[sensor]\nkind = \"sim\"\nframe_rate_hz = 10\nexposure_ms = 150\n",
     {"bench.toml:4: sensor.exposure_ms = 150 is longer than the frame period 100 ms"}},
    {"default exposure too long for 20 Hz",
     "[sensor]\nkind = \"sim\"\nframe_rate_hz = 20\n",
     {"bench.toml:3: sensor.frame_rate_hz = 20 makes the frame period shorter than the default exposure"}},
    {"unknown kind",
     "[turntable]\nkind = \"usb\"\n",
     {"bench.toml:2: turntable.kind = \"usb\" is not one of \"sim\", \"serial\", \"tcp\""}},
    {"parport is for the sensor only",
     "[star_simulator]\nkind = \"parport\"\n",
     {"bench.toml:2: star_simulator.kind = \"parport\" is not one of"}},
    {"missing kind",
     "[turntable]\nretries = 1\n",
     {"bench.toml:1: turntable.kind is required in [turntable]"}},
    {"typo in a key",
     "[turntable]\nkind = \"sim\"\n[turntable.outer]\nrate_deg_sec = 5\n",
     {"bench.toml:4: unknown key turntable.outer.rate_deg_sec (allowed here:", "rate_deg_s"}},
    {"unknown top-level table", "[turntabel]\nkind = \"sim\"\n", {"bench.toml:1: unknown key turntabel"}},
    {"wrong type",
     "[turntable]\nkind = \"sim\"\n[turntable.inner]\ndwell_ms = \"fast\"\n",
     {"bench.toml:4: turntable.inner.dwell_ms = \"fast\" must be an integer"}},
    {"float for an integer",
     "[turntable]\nkind = \"sim\"\nretries = 1.5\n",
     {"bench.toml:3: turntable.retries = 1.5 must be an integer"}},
    {"serial without path",
     "[star_simulator]\nkind = \"serial\"\n",
     {"bench.toml:1: star_simulator.path is required in [star_simulator]"}},
    {"serial path not a device",
     "[turntable]\nkind = \"serial\"\npath = \"COM3\"\n",
     {"bench.toml:3: turntable.path = \"COM3\" must be a device file"}},
    {"tcp without host",
     "[sensor]\nkind = \"tcp\"\nport = 6100\n",
     {"bench.toml:1: sensor.host is required"}},
    {"port out of range",
     "[sensor]\nkind = \"tcp\"\nhost = \"bridge\"\nport = 70000\n",
     {"bench.toml:4: sensor.port = 70000 is outside 1 .. 65535"}},
    {"key of another kind",
     "[turntable]\nkind = \"tcp\"\nhost = \"h\"\nbaud = 9600\n",
     {"bench.toml:4: unknown key turntable.baud"}},
    {"sign not +-1",
     "[turntable]\nkind = \"sim\"\n[turntable.outer]\nsign = 2\n",
     {"bench.toml:4: turntable.outer.sign = 2 must be 1 or -1"}},
    {"rate above the ICD's maximum",
     "[turntable]\nkind = \"sim\"\n[turntable.outer]\nrate_deg_s = 60.0\n",
     {"bench.toml:4: turntable.outer.rate_deg_s = 60.0 is outside > 0 and <= 50 deg/s"}},
    {"limits inverted",
     "[turntable]\nkind = \"sim\"\n[turntable.inner]\nmin_deg = 10\nmax_deg = -10\n",
     {"bench.toml:5: turntable.inner.max_deg = -10 leaves no range"}},
    {"faults on real hardware",
     "[turntable]\nkind = \"serial\"\npath = \"/dev/ttyS0\"\n[turntable.faults]\ndrop_probability = 0.1\n",
     {"bench.toml:4: [turntable.faults] applies only to kind = \"sim\""}},
    {"simulated time with a served instrument",
     "[bench]\nclock = \"simulated\"\n[sensor]\nkind = \"sim\"\ntransport = \"tcp\"\n",
     {"bench.toml:2: bench.clock = \"simulated\" needs every instrument kind = \"sim\" with transport = "
      "\"inprocess\""}},
    {"probability above 1",
     "[sensor]\nkind = \"sim\"\n[sensor.faults]\nstar_lost_probability = 1.5\n",
     {"bench.toml:4: sensor.faults.star_lost_probability = 1.5 is outside 0 .. 1"}},
    {"bad time window",
     "[sensor]\nkind = \"sim\"\n[sensor.faults]\nstar_lost_during_ms = [[2000, 1000]]\n",
     {"bench.toml:4: sensor.faults.star_lost_during_ms = [[2000, 1000]] must be a list of [from_ms, to_ms] "
      "pairs"}},
    {"unknown sensitive area",
     "[sensor]\nkind = \"sim\"\n[sensor.sim.pixel]\nsensitive_area = \"round\"\n",
     {"bench.toml:4: sensor.sim.pixel.sensitive_area = \"round\" is not one of"}},
    {"even centroid window",
     "[sensor]\nkind = \"sim\"\n[sensor.sim.on_board]\ncentroid_window_px = 4\n",
     {"bench.toml:4: sensor.sim.on_board.centroid_window_px = 4 must be odd"}},
    {"nan",
     "[sensor]\nkind = \"sim\"\n[sensor.sim.pixel]\nsigma_px = nan\n",
     {"bench.toml:4: sensor.sim.pixel.sigma_px = nan must be a finite number"}},
    {"unknown centroid mode",
     "[sensor]\nkind = \"sim\"\n[sensor.sim]\ncentroid_mode = \"model\"\n",
     {"bench.toml:4: sensor.sim.centroid_mode = \"model\" is not one of \"rendered\", \"truth\""}},
    {"truth noise out of range",
     "[sensor]\nkind = \"sim\"\n[sensor.sim]\ncentroid_mode = \"truth\"\ntruth_noise_px = 1.5\n",
     {"bench.toml:5: sensor.sim.truth_noise_px = 1.5 is outside 0 .. 1 px"}},
    {"truth noise on a rendered sensor",
     "[sensor]\nkind = \"sim\"\n[sensor.sim]\ntruth_noise_px = 0.01\n",
     {"bench.toml:4: sensor.sim.truth_noise_px = 0.01 applies only to centroid_mode = \"truth\""}},
    {"a data sheet for the simulated sensor",
     "[sensor]\nkind = \"sim\"\n[sensor.photometry]\ngain_e_per_grey = 10\n",
     {"bench.toml:3: [sensor.photometry] applies only to a real sensor"}},
    {"a data sheet without its three figures",
     "[sensor]\nkind = \"tcp\"\nhost = \"h\"\n[sensor.photometry]\nfill_factor = 1\n",
     {"bench.toml:4: sensor.photometry.gain_e_per_grey is required in [sensor.photometry]",
      "bench.toml:4: sensor.photometry.read_noise_e is required",
      "bench.toml:4: sensor.photometry.sigma_px is required"}},
    {"data sheet values out of range, of the wrong type, unknown",
     "[sensor]\nkind = \"tcp\"\nhost = \"h\"\n[sensor.photometry]\ngain_e_per_grey = 0\nread_noise_e = -1\n"
     "sigma_px = \"wide\"\nbackground_mean_grey = 70000\ncentroid_window_px = 6\ngain = 2\n",
     {"bench.toml:5: sensor.photometry.gain_e_per_grey = 0 is outside > 0 and <= 1000000 e-/grey",
      "bench.toml:6: sensor.photometry.read_noise_e = -1 is outside 0 .. 1000000 e-",
      "bench.toml:7: sensor.photometry.sigma_px = \"wide\" must be a number",
      "bench.toml:8: sensor.photometry.background_mean_grey = 70000 is outside 0 .. 65535 grey",
      "bench.toml:9: sensor.photometry.centroid_window_px = 6 must be odd and inside 3 .. 63 px",
      "bench.toml:10: unknown key sensor.photometry.gain"}},
    {"a fill factor below 1 without the sensitive area's shape",
     "[sensor]\nkind = \"parport\"\n[sensor.photometry]\ngain_e_per_grey = 79\nread_noise_e = 16\nsigma_px = "
     "0.5\nfill_factor = 0.8\n",
     {"bench.toml:7: sensor.photometry.fill_factor = 0.8 is below 1: give sensitive_area"}},
    {"the whole pixel with a fill factor below 1",
     "[sensor]\nkind = \"parport\"\n[sensor.photometry]\ngain_e_per_grey = 79\nread_noise_e = 16\nsigma_px = "
     "0.5\nsensitive_area = \"full\"\nfill_factor = 0.8\n",
     {"bench.toml:7: sensor.photometry.sensitive_area = \"full\" is the whole pixel, which needs fill_factor "
      "= 1"}},
    {"TOML syntax", "[sensor]\nkind = \n", {"bench.toml:2: TOML syntax error"}},
    {"every issue of the file, in file order",
     "[turntable]\nkind = \"sim\"\nretries = 99\n[sensor]\nkind = \"sim\"\nframe_rate_hz = 99\nmodle = "
     "\"x\"\n",
     {"bench.toml:3: turntable.retries = 99 is outside 0 .. 10\nbench.toml:6: sensor.frame_rate_hz = 99 is "
      "outside 1 .. 50 Hz\n"
      "bench.toml:7: unknown key sensor.modle"}},
};

INSTANTIATE_TEST_SUITE_P(Table, BadBenchFile, ::testing::ValuesIn(kBadBenches));

TEST(BenchConfig, MissingFileIsNotFound) {
  const auto cfg = loadBenchConfig(testing::configsDir() / "benches" / "no-such-bench.toml");
  ASSERT_FALSE(cfg);
  EXPECT_EQ(cfg.error().code, Errc::NotFound);
  EXPECT_THAT(cfg.error().message, HasSubstr("no-such-bench.toml"));
}

TEST(BenchConfig, ADirectoryIsNotABenchFile) {
  const auto cfg = loadBenchConfig(testing::configsDir() / "benches");
  ASSERT_FALSE(cfg);
  EXPECT_EQ(cfg.error().code, Errc::Io);
}

}  // namespace
}  // namespace sb::acq
