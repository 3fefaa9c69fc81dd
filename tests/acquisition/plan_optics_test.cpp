// Plans checked against the optics: a position whose star would image with its centroid window
// off the detector is refused at validation, naming the procedure, the position and the usable
// angle range; the field coverage of a valid plan is reported per procedure.

#include "acquisition/plan_optics.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <string>

#include "acquisition/bench_config.h"
#include "acquisition/campaign_config.h"
#include "acquisition/plan.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

std::string fieldScan(const std::string& fieldOuter) {
  return "[campaign]\nname = \"c\"\n[[procedure]]\ntype = \"scurve_field\"\nname = \"field-x\"\n"
         "axis = \"outer\"\nfield_outer_deg = " +
         fieldOuter +
         "\nfield_inner_deg = 0.0\nstart_deg = 0.0\nstep_deg = 0.0004\ncount = 150\nsamples = 3\n"
         "approach = \"positive\"\n";
}

BenchConfig idealBench() {
  BenchConfig bench = defaultBenchConfig();
  bench.sensor.sim = sensorSimPreset(devices::sim::SensorPreset::Ideal);
  return bench;
}

TEST(PlanOptics, UsableAreaKeepsTheCentroidWindowAndOnePixelInside) {
  BenchConfig bench = defaultBenchConfig();
  const UsableImageArea a = usableImageArea(bench);  // 5 px window, 1024 px
  EXPECT_EQ(a.minXPx, 3.0);
  EXPECT_EQ(a.maxXPx, 1020.0);
  bench.sensor.sim.onBoard.centroidWindowPx = 9;
  EXPECT_EQ(usableImageArea(bench).minYPx, 5.0);
  EXPECT_EQ(usableImageArea(bench).maxYPx, 1018.0);
}

TEST(PlanOptics, UsableRangeOnTheIdealSensorIsTheArctangentOfTheHalfWidth) {
  // Ideal optics, inner 0: x = 511.5 + f tan(outer), f = 512 / tan(10 deg); x in [3, 1020].
  const BenchConfig bench = idealBench();
  const auto geometry = benchGeometry(bench);
  ASSERT_TRUE(geometry);
  const double f = 512.0 / std::tan(10.0 / kRadToDeg);
  const auto range = usableAngleRange(*geometry, usableImageArea(bench), devices::Axis::Outer, 0.0);
  ASSERT_TRUE(range);
  EXPECT_NEAR(range->minDeg, -std::atan(508.5 / f) * kRadToDeg, 1e-7);
  EXPECT_NEAR(range->maxDeg, std::atan(508.5 / f) * kRadToDeg, 1e-7);
  // Held far out on the other axis, no angle of this one brings the star on the detector.
  EXPECT_FALSE(usableAngleRange(*geometry, usableImageArea(bench), devices::Axis::Outer, 30.0));
}

TEST(PlanOptics, OuterMinusTenOnTheTwentyDegreeFieldIsRefusedNamingTheRange) {
  const BenchConfig bench = defaultBenchConfig();
  const auto campaign = parseCampaignConfig(fieldScan("[0.0, -10.0]"), "f.toml", bench);
  ASSERT_TRUE(campaign) << campaign.error().message;  // within the turntable's limits
  const auto plan = expandPlan(*campaign, bench);
  ASSERT_FALSE(plan);
  EXPECT_EQ(plan.error().code, Errc::Config);
  const std::string& m = plan.error().message;
  EXPECT_THAT(
      m,
      HasSubstr("plan: procedure \"field-x\" (sequence \"field-x@-10deg\") position 0 "
                "(outer -10 deg, inner 0 deg) images the star at x = 0.1 px"));  // the lab axis at x = 512.1
  EXPECT_THAT(m, HasSubstr("its 5 px centroid window would leave the 1024 x 1024 px detector"));
  EXPECT_THAT(m, HasSubstr("at inner 0 deg the outer axis keeps it on the detector only within -9.9"));
}

TEST(PlanOptics, TheLastPositionOfAScanRunningOffTheEdgeIsTheOneNamed) {
  // From 9.9 deg, 150 steps of 0.0004 deg reach 9.9596 deg: past the lab sensor's edge (~9.93).
  const BenchConfig bench = defaultBenchConfig();
  const auto plan = expandPlan(*parseCampaignConfig(fieldScan("[9.9]"), "f.toml", bench), bench);
  ASSERT_FALSE(plan);
  EXPECT_THAT(plan.error().message, HasSubstr("sequence \"field-x@9.9deg\") position "));
  EXPECT_THAT(plan.error().message, ::testing::Not(HasSubstr("position 0 ")));
}

TEST(PlanOptics, InnerAxisOffTheDetectorBlamesTheInnerRange) {
  const BenchConfig bench = defaultBenchConfig();
  const std::string text =
      "[campaign]\nname = \"c\"\n[[procedure]]\ntype = \"scurve\"\nname = \"y\"\naxis = \"inner\"\n"
      "start_deg = 10.5\nstep_deg = 0.01\ncount = 150\nsamples = 3\n";
  const auto plan = expandPlan(*parseCampaignConfig(text, "y.toml", bench), bench);
  ASSERT_FALSE(plan);
  EXPECT_THAT(plan.error().message, HasSubstr("at outer 0 deg the inner axis keeps it on the detector only"));
}

TEST(PlanOptics, CoverageOfTheFieldScansGivesTheExtremesPerProcedure) {
  const BenchConfig bench = idealBench();
  const auto plan = expandPlan(*parseCampaignConfig(fieldScan("[0.0, 8.0]"), "f.toml", bench), bench);
  ASSERT_TRUE(plan) << plan.error().message;
  const auto coverage = fieldCoverage(*plan, bench);
  ASSERT_TRUE(coverage);
  ASSERT_EQ(coverage->size(), 1u);
  const FieldCoverage& c = coverage->front();
  EXPECT_EQ(c.procedure, "field-x");
  EXPECT_EQ(c.positions, 300);
  const double f = 512.0 / std::tan(10.0 / kRadToDeg);
  EXPECT_NEAR(c.minXPx, 511.5, 1e-9);
  EXPECT_NEAR(c.maxXPx, 511.5 + f * std::tan(8.0596 / kRadToDeg), 1e-6);
  EXPECT_NEAR(c.minYPx, 511.5, 1e-9);
  EXPECT_NEAR(c.maxYPx, 511.5, 1e-9);
  EXPECT_EQ(c.minOuterDeg, 0.0);
  EXPECT_NEAR(c.maxOuterDeg, 8.0596, 1e-9);
  const std::string text = describePlan(*plan, bench);
  EXPECT_THAT(text, HasSubstr("Field coverage (usable image centres x 3 .. 1020 px, y 3 .. 1020 px"));
  EXPECT_THAT(text, HasSubstr("  field-x: 300 positions, x 511.5 .. "));
  EXPECT_THAT(text, HasSubstr("outer 0 .. 8.0596 deg, inner 0 .. 0 deg"));
}

}  // namespace
}  // namespace sb::acq
