// [sensor.sim] preset and the lab sensor's keys: defaults, overrides, refusals, legacy texts.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "acquisition/bench_config.h"
#include "devices/sim/sensor_model.h"

namespace sb::acq {
namespace {

using devices::sim::SensorPreset;
using devices::sim::SensorSimParams;
using ::testing::HasSubstr;

TEST(SensorPresetConfig, TheDefaultSensorIsTheLabPresetOfTheDevicesLayer) {
  // The bench file's struct and devices::sim::SensorSimParams::lab() cannot drift apart.
  EXPECT_EQ(SensorSim{}, sensorSimPreset(SensorPreset::Lab));
  EXPECT_EQ(defaultBenchConfig().sensor.sim.preset, SensorPreset::Lab);
  const auto lab = SensorSimParams::lab();
  const SensorSim s;
  EXPECT_EQ(s.optics, lab.optics);
  EXPECT_EQ(s.pixel, lab.pixel);
  EXPECT_EQ(s.pixel.area, lab.pixel.area);
  EXPECT_EQ(s.pixel.sigmaPx, lab.pixel.sigmaPx);
  EXPECT_EQ(s.optics.mountZDeg, lab.optics.mountZDeg);
  EXPECT_NE(s.optics.mountZDeg, 0.0);
  EXPECT_TRUE(s.map.any());
  EXPECT_TRUE(s.field.any());
}

TEST(SensorPresetConfig, TheAnalysisGeometryIsTheSimulatedSensorsGeometry) {
  // Both are built from the one optics type and the turntable's axis signs.
  BenchConfig bench;
  bench.turntable.outer.sign = -1;
  bench.sensor.sim.optics.collimatorAzimuthDeg = 0.02;
  bench.sensor.sim.optics.distortion.k1 = 0.01;
  auto params = SensorSimParams::lab();
  params.optics = bench.sensor.sim.optics;
  params.axisSigns = imageAxisSigns(bench);
  const auto model = devices::sim::SensorModel::create(params);
  ASSERT_TRUE(model) << model.error().message;
  const auto geometry = benchGeometry(bench);
  ASSERT_TRUE(geometry) << geometry.error().message;
  EXPECT_EQ(geometry->params(), model->geometry().params());
  EXPECT_EQ(geometry->params().signX, -1);
  EXPECT_DOUBLE_EQ(geometry->params().principalXPx, 512.1);
}

TEST(SensorPresetConfig, IdealPresetIsTodaysPureSineSensor) {
  const auto cfg = parseBenchConfig("[sensor]\nkind = \"sim\"\n[sensor.sim]\npreset = \"ideal\"\n", "b.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  const auto& sim = cfg->sensor.sim;
  EXPECT_EQ(sim, sensorSimPreset(SensorPreset::Ideal));
  EXPECT_EQ(sim.pixel.area, analysis::SensitiveArea::Left);
  EXPECT_DOUBLE_EQ(sim.pixel.sigmaPx, 0.333);
  EXPECT_DOUBLE_EQ(sim.optics.principalXPx, 511.5);
  EXPECT_DOUBLE_EQ(sim.optics.mountZDeg, 0.0);
  EXPECT_FALSE(sim.map.any());
  EXPECT_FALSE(sim.field.any());
}

TEST(SensorPresetConfig, KeysOverrideThePresetWhereverTheyAreWritten) {
  const auto cfg = parseBenchConfig(
      "[sensor]\nkind = \"sim\"\n[sensor.sim]\npreset = \"ideal\"\nclock_drift_ppm = 5.0\n"
      "design_magnitude = 3.5\n[sensor.sim.optics]\nmount_z_deg = 0.2\n"
      "[sensor.sim.pixel]\nsensitive_area = \"l-shape\"\nl_shape_aspect = 1.5\nmirror_y = true\n"
      "[sensor.sim.map]\ncentre_scatter_px = 0.05\nshared_offset_x_px = -0.02\nshared_offset_y_px = 0.01\n"
      "fill_factor_scatter = 0.01\nprnu = 0.02\ndsnu_grey = 0.1\nhot_pixel_fraction = 0.001\nhot_pixel_grey "
      "= 1.0\n"
      "map_seed = 77\n"
      "[sensor.sim.field]\nillumination_cos_power = 4.0\nvignetting_at_edge = 0.2\nsigma_growth_at_edge = "
      "0.1\n"
      "coma_weight_at_edge = 0.05\ncoma_shift_at_edge_px = 0.3\ncoma_sigma_px = 0.5\n"
      "astigmatism_on_axis = 0.1\nastigmatism_at_edge = -0.3\nfocal_plane_tilt_at_edge = 0.2\n",
      "b.toml");
  ASSERT_TRUE(cfg) << cfg.error().describe();
  const auto& s = cfg->sensor.sim;
  EXPECT_EQ(s.preset, SensorPreset::Ideal);
  EXPECT_DOUBLE_EQ(s.clockDriftPpm, 5.0);
  EXPECT_DOUBLE_EQ(*s.designMagnitude, 3.5);
  EXPECT_DOUBLE_EQ(s.optics.mountZDeg, 0.2);
  EXPECT_DOUBLE_EQ(s.optics.principalXPx, 511.5);  // not written: the ideal preset's
  EXPECT_EQ(s.pixel.area, analysis::SensitiveArea::LShape);
  EXPECT_DOUBLE_EQ(s.pixel.lShapeAspect, 1.5);
  EXPECT_TRUE(s.pixel.mirrorY);
  EXPECT_DOUBLE_EQ(s.map.centreScatterPx, 0.05);
  EXPECT_DOUBLE_EQ(s.map.sharedOffsetXPx, -0.02);
  EXPECT_DOUBLE_EQ(s.map.sharedOffsetYPx, 0.01);
  EXPECT_DOUBLE_EQ(s.map.fillFactorScatter, 0.01);
  EXPECT_DOUBLE_EQ(s.map.prnu, 0.02);
  EXPECT_DOUBLE_EQ(s.map.dsnuGrey, 0.1);
  EXPECT_DOUBLE_EQ(s.map.hotPixelFraction, 0.001);
  EXPECT_DOUBLE_EQ(s.map.hotPixelGrey, 1.0);
  EXPECT_EQ(s.map.mapSeed, 77u);
  EXPECT_DOUBLE_EQ(s.field.illuminationCosPower, 4.0);
  EXPECT_DOUBLE_EQ(s.field.vignettingAtEdge, 0.2);
  EXPECT_DOUBLE_EQ(s.field.sigmaGrowthAtEdge, 0.1);
  EXPECT_DOUBLE_EQ(s.field.comaWeightAtEdge, 0.05);
  EXPECT_DOUBLE_EQ(s.field.comaShiftAtEdgePx, 0.3);
  EXPECT_DOUBLE_EQ(s.field.comaSigmaPx, 0.5);
  EXPECT_DOUBLE_EQ(s.field.astigmatismOnAxis, 0.1);
  EXPECT_DOUBLE_EQ(s.field.astigmatismAtEdge, -0.3);
  EXPECT_DOUBLE_EQ(s.field.focalPlaneTiltAtEdge, 0.2);
}

TEST(SensorPresetConfig, BadPresetAndOutOfRangeKeysAreNamed) {
  const auto cfg = parseBenchConfig(
      "[sensor]\nkind = \"sim\"\n[sensor.sim]\npreset = \"paper\"\n[sensor.sim.map]\nprnu = 0.5\nfoo = 1\n"
      "[sensor.sim.field]\ncoma_weight_at_edge = 0.9\nastigmatism_at_edge = 0.5\nfocal_plane_tilt_at_edge = "
      "-0.6\n",
      "b.toml");
  ASSERT_FALSE(cfg);
  EXPECT_THAT(cfg.error().message, HasSubstr("sensor.sim.preset"));
  EXPECT_THAT(cfg.error().message, HasSubstr("\"lab\", \"ideal\""));
  EXPECT_THAT(cfg.error().message, HasSubstr("sensor.sim.map.prnu"));
  EXPECT_THAT(cfg.error().message, HasSubstr("unknown key sensor.sim.map.foo"));
  EXPECT_THAT(cfg.error().message, HasSubstr("sensor.sim.field.coma_weight_at_edge"));
  EXPECT_THAT(cfg.error().message, HasSubstr("sensor.sim.field.astigmatism_at_edge"));
  EXPECT_THAT(cfg.error().message, HasSubstr("sensor.sim.field.focal_plane_tilt_at_edge"));
}

TEST(SensorPresetConfig, ATextWithoutPresetIsLabForABenchFileIdealForALegacySession) {
  const std::string text = "[sensor]\nkind = \"sim\"\n[sensor.sim.pixel]\nfill_factor = 0.85\n";
  const auto file = parseBenchConfig(text, "b.toml");
  ASSERT_TRUE(file);
  EXPECT_EQ(file->sensor.sim.preset, SensorPreset::Lab);
  EXPECT_TRUE(file->sensor.sim.map.any());
  const auto legacy = parseBenchConfig(text, "b.toml (as stored)", {SensorPreset::Ideal});
  ASSERT_TRUE(legacy);
  EXPECT_EQ(legacy->sensor.sim.preset, SensorPreset::Ideal);
  EXPECT_FALSE(legacy->sensor.sim.map.any());
  EXPECT_DOUBLE_EQ(legacy->sensor.sim.pixel.fillFactor, 0.85);
  EXPECT_EQ(legacy->sensor.sim.pixel.area, analysis::SensitiveArea::Left);
  // An empty stored text (the embedded bench of an old session) is the ideal sensor too.
  const auto empty = parseBenchConfig("", "embedded (as stored)", {SensorPreset::Ideal});
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->sensor.sim, sensorSimPreset(SensorPreset::Ideal));
  // A stored text that names its preset keeps it whatever the default.
  const auto named = parseBenchConfig("[sensor]\nkind = \"sim\"\n[sensor.sim]\npreset = \"lab\"\n",
                                      "b (as stored)", {SensorPreset::Ideal});
  ASSERT_TRUE(named);
  EXPECT_EQ(named->sensor.sim, sensorSimPreset(SensorPreset::Lab));
}

TEST(SensorPresetConfig, SessionsBeforeVersion020PredateThePresets) {
  EXPECT_TRUE(predatesSensorPresets("0.1.0"));
  EXPECT_TRUE(predatesSensorPresets("0.1.9"));
  EXPECT_FALSE(predatesSensorPresets("0.2.0"));
  EXPECT_FALSE(predatesSensorPresets("0.10.0"));
  EXPECT_FALSE(predatesSensorPresets("1.0.0"));
  EXPECT_FALSE(predatesSensorPresets("test"));
  EXPECT_FALSE(predatesSensorPresets("0.1"));
  EXPECT_FALSE(predatesSensorPresets(""));
}

}  // namespace
}  // namespace sb::acq
