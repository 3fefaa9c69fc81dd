// Known-answer tests of the calibration (the paper's section 5) through the program: a grid
// campaign on the embedded simulated bench whose sensor reports the true image position (the
// `truth` centroid mode, so no S-curve) and whose turntable has no angle error, then
// `analyse 1 --json`. Without noise the calibration must come back to better than 0.01 arcsec with
// the bench file's optics; with chosen optics and a little noise, within its stated standard errors.

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>
#include <string>
#include <utility>

#include "acquisition/bench_config.h"
#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

// The paper's calibration grid: 9 x 9 positions over +-8 deg in 2 deg steps; two samples a position
// keep the run short (the truth mode needs no averaging).
constexpr const char* kGridCampaign = R"toml(
[campaign]
name = "known-answer-grid"
operator = "test"

[star]
magnitude = 4.0
band_nm = [560, 820]

[sampling]
samples = 2

[[procedure]]
type = "grid"
name = "calibration"
outer_min_deg = -8.0
outer_max_deg = 8.0
outer_step_deg = 2.0
inner_min_deg = -8.0
inner_max_deg = 8.0
inner_step_deg = 2.0
)toml";
constexpr int kSamplesPerPosition = 2;
constexpr int kGridPositions = 81;

// The turntable's repeatable angle error switched on or off, the sensor in the truth mode with
// `noisePx`, and `optics` (the lines of a [sensor.sim.optics] table; empty: the lab preset's).
std::string knownAnswerBench(bool angleError, double noisePx, const std::string& optics = "") {
  std::string text = "[turntable]\nkind = \"sim\"\n[turntable.sim]\nangle_error = ";
  text += angleError ? "true" : "false";
  text += "\n[sensor]\nkind = \"sim\"\n[sensor.sim]\ncentroid_mode = \"truth\"\ntruth_noise_px = ";
  text += std::to_string(noisePx) + "\n";
  if (!optics.empty()) text += "[sensor.sim.optics]\n" + optics;
  return text;
}

struct Calibrated {
  nlohmann::json calibration;  // the analysis' "calibration" object
  std::string storedBenchText;
};

// Runs the grid on `benchText`, then analyses the stored session.
Calibrated calibrateOn(const std::string& benchText) {
  Workdir dir;
  dir.write("grid.toml", kGridCampaign);
  dir.write("bench.toml", benchText);
  const auto run = runProgram(dir, {"run", "grid.toml", "--bench", "bench.toml"});
  EXPECT_EQ(run.exitCode, 0) << run.err;
  EXPECT_EQ(run.lastOutLine(), "session 1") << run.out;
  const auto analysed = runProgram(dir, {"analyse", "1", "--json"});
  EXPECT_EQ(analysed.exitCode, 0) << analysed.err;
  Calibrated out;
  if (analysed.exitCode != 0 || analysed.outLines().empty()) return out;
  const auto json = nlohmann::json::parse(analysed.outLines().front(), nullptr, false);
  EXPECT_FALSE(json.is_discarded()) << analysed.out;
  if (json.is_discarded()) return out;
  EXPECT_TRUE(json.contains("calibration")) << json["not_computed"].dump(1);
  if (json.contains("calibration")) out.calibration = json["calibration"];
  auto store = db::Store::openReadOnly(dir.file("starbench.sqlite"));
  EXPECT_TRUE(store.has_value()) << store.error().message;
  if (store) {
    auto session = store->session(1);
    EXPECT_TRUE(session.has_value()) << session.error().message;
    if (session) out.storedBenchText = session->info.benchText;
  }
  return out;
}

double parameter(const nlohmann::json& calibration, const std::string& name) {
  return calibration["parameters"][name]["value"].get<double>();
}
double standardError(const nlohmann::json& calibration, const std::string& name) {
  return calibration["parameters"][name]["se"].get<double>();
}

double focalPx(double fieldOfViewDeg) {
  return 512.0 / std::tan(0.5 * fieldOfViewDeg * std::numbers::pi / 180.0);
}

TEST(CalibrationKnownAnswer, NoiseFreeTruthCentroidsCalibrateBetterThanTenMilliarcsec) {
  const auto result = calibrateOn(knownAnswerBench(false, 0.0));
  const auto& cal = result.calibration;
  ASSERT_FALSE(cal.is_null());
  EXPECT_EQ(cal["positions"], kGridPositions);
  EXPECT_EQ(cal["positions_missing"], 0);
  EXPECT_LT(cal["accuracy_arcsec"]["before"]["total"].get<double>(), 0.01) << cal.dump(1);
  // What is left is the wire's Q16.16 rounding (1 / 65536 / sqrt 12 = 4.4e-6 px).
  EXPECT_LT(cal["rms_residual_px"].get<double>(), 1e-5);

  // The lab preset's optics (bench defaults): 20 deg over 1024 px, k1 = 0, a -0.04 deg roll, the
  // optical axis at (512.1, 511.8) px.
  EXPECT_NEAR(cal["focal_length_px"].get<double>(), focalPx(20.0), 1e-3);
  EXPECT_NEAR(cal["k1"].get<double>(), 0.0, 1e-5);
  EXPECT_NEAR(cal["roll_deg"].get<double>(), -0.04, 1e-5);
  EXPECT_NEAR(parameter(cal, "principal_x_px"), 512.1, 1e-3);
  EXPECT_NEAR(parameter(cal, "principal_y_px"), 511.8, 1e-3);

  // The stored session says how it was recorded.
  const auto stored = acq::parseBenchConfig(result.storedBenchText, "stored bench");
  ASSERT_TRUE(stored) << stored.error().message;
  EXPECT_EQ(stored->sensor.sim.centroidMode, devices::sim::CentroidMode::Truth);
  EXPECT_EQ(stored->sensor.sim.truthNoisePx, 0.0);
  EXPECT_FALSE(stored->turntable.sim.angleErrorEnabled);
}

TEST(CalibrationKnownAnswer, TheTurntablesAngleErrorIsWhatANoiseFreeGridOtherwiseShows) {
  // The contrast to the test above: the same noise-free grid with the ICD's angle error on
  // (-0.45 .. +0.34 arcsec, smooth harmonics the fit mostly absorbs into the optics) no longer
  // calibrates to 0.01 arcsec (it gives 0.020).
  const auto result = calibrateOn(knownAnswerBench(true, 0.0));
  const auto& cal = result.calibration;
  ASSERT_FALSE(cal.is_null());
  EXPECT_GT(cal["accuracy_arcsec"]["before"]["total"].get<double>(), 0.01) << cal.dump(1);
}

TEST(CalibrationKnownAnswer, ChosenOpticsComeBackWithinTheirStandardErrors) {
  constexpr double kNoisePx = 0.01;
  constexpr double kFovDeg = 18.0;
  constexpr double kK1 = 0.05;
  constexpr double kRollDeg = 0.25;
  const std::string optics =
      "fov_deg = 18.0\nprincipal_x_px = 515.25\nprincipal_y_px = 508.5\nmount_x_deg = 0.05\n"
      "mount_y_deg = -0.03\nmount_z_deg = 0.25\nk1 = 0.05\ncollimator_azimuth_deg = 0.1\n"
      "collimator_elevation_deg = -0.05\n";
  const auto result = calibrateOn(knownAnswerBench(false, kNoisePx, optics));
  const auto& cal = result.calibration;
  ASSERT_FALSE(cal.is_null());
  ASSERT_EQ(cal["positions"], kGridPositions);

  // What the issue requires back: focal length, radial distortion and roll, each within 3 of its
  // stated standard errors.
  const auto within = [&](const std::string& name, double truth, double sigmas) {
    ASSERT_TRUE(cal["parameters"][name]["fitted"].get<bool>()) << name;
    const double se = standardError(cal, name);
    EXPECT_GT(se, 0.0) << name;
    EXPECT_LE(std::abs(parameter(cal, name) - truth), sigmas * se)
        << name << " = " << parameter(cal, name) << " +- " << se << ", bench " << truth;
  };
  within("focal_length_px", focalPx(kFovDeg), 3.0);
  within("k1", kK1, 3.0);
  within("mount_z_deg", kRollDeg, 3.0);
  // The tilts, principal point and collimator are degenerate with each other to first order
  // (analysis/calibration.h); fitted together on this grid they still agree with the bench.
  const std::pair<const char*, double> others[] = {
      {"principal_x_px", 515.25}, {"principal_y_px", 508.5},       {"mount_x_deg", 0.05},
      {"mount_y_deg", -0.03},     {"collimator_azimuth_deg", 0.1}, {"collimator_elevation_deg", -0.05}};
  for (const auto& [name, truth] : others) {
    if (cal["parameters"][name]["fitted"].get<bool>()) within(name, truth, 4.0);
  }

  // The accuracy is the noise left in each position's mean: sigma / sqrt(samples) per axis, less
  // the parameters' share of the residual degrees of freedom, seen from the focal length.
  const double dof = 2.0 * kGridPositions - 9.0;
  const double perAxisPx =
      kNoisePx / std::sqrt(kSamplesPerPosition) * std::sqrt(dof / (2.0 * kGridPositions));
  const double expectedTotalArcsec =
      std::sqrt(2.0) * perAxisPx / focalPx(kFovDeg) * 180.0 / std::numbers::pi * 3600.0;
  const double total = cal["accuracy_arcsec"]["before"]["total"].get<double>();
  // 162 residuals: the rms is known to about 6 %; 30 % is five times that.
  EXPECT_NEAR(total, expectedTotalArcsec, 0.3 * expectedTotalArcsec) << cal["accuracy_arcsec"].dump();
}

}  // namespace
}  // namespace sb::testing
