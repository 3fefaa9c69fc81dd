// In-range but absurd plans: an S-curve scan shorter than one pixel is refused at validation
// (unless analyse = false), a plan estimated beyond a week is warned about.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "acquisition/bench_config.h"
#include "acquisition/campaign_config.h"
#include "acquisition/plan.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;

std::string scurve(const std::string& extra, int count = 15, const std::string& step = "0.0004") {
  return "[campaign]\nname = \"c\"\n[[procedure]]\ntype = \"scurve\"\nname = \"tiny-x\"\naxis = \"outer\"\n"
         "start_deg = 0.0\nstep_deg = " +
         step + "\ncount = " + std::to_string(count) + "\nsamples = 3\n" + extra;
}

TEST(PlanSanity, ScanShorterThanOnePixelIsAValidationError) {
  // 14 steps of 0.0004 deg at 2903.7 px/rad: 0.284 px (the paper's 150 positions span 3 px).
  const auto cfg = parseCampaignConfig(scurve(""), "tiny.toml", defaultBenchConfig());
  ASSERT_FALSE(cfg);
  EXPECT_EQ(cfg.error().code, Errc::Config);
  EXPECT_THAT(cfg.error().message,
              HasSubstr("tiny.toml:9: procedure[1].count = 15 makes the scan of \"tiny-x\" span 0.284 px "
                        "(0.0004 deg x 14 steps), less than the one pixel an S-curve analysis needs"));
  EXPECT_THAT(cfg.error().message, HasSubstr("set analyse = false"));
}

TEST(PlanSanity, AnalyseFalseLetsAShortScanThroughAndIsKeptInThePlan) {
  const auto cfg = parseCampaignConfig(scurve("analyse = false\n"), "tiny.toml", defaultBenchConfig());
  ASSERT_TRUE(cfg) << cfg.error().message;
  EXPECT_FALSE(cfg->procedures[0].analyse);
  const auto plan = expandPlan(*cfg, defaultBenchConfig());
  ASSERT_TRUE(plan);
  EXPECT_THAT(plan->sequences[0].parametersJson, HasSubstr("\"analyse\":false"));
  EXPECT_THAT(parseCampaignConfig(scurve("analyse = 1\n"), "t.toml", defaultBenchConfig()).error().message,
              HasSubstr("procedure[1].analyse = 1 must be true or false"));
}

TEST(PlanSanity, OnePixelIsEnoughAndTheSpanFollowsTheBenchPlateScale) {
  // 35 steps: 0.71 px on the default 20 deg field; on a 5 deg field (4x the plate scale) 2.8 px.
  EXPECT_FALSE(parseCampaignConfig(scurve("", 36), "t.toml", defaultBenchConfig()));
  BenchConfig narrow = defaultBenchConfig();
  narrow.sensor.sim.optics.fieldOfViewDeg = 5.0;
  EXPECT_TRUE(parseCampaignConfig(scurve("", 36), "t.toml", narrow));
  EXPECT_TRUE(parseCampaignConfig(scurve("", 51), "t.toml", defaultBenchConfig()));  // 1.01 px
}

TEST(PlanSanity, ShortScanAtAFieldPointNamesThePoint) {
  const std::string text =
      "[campaign]\nname = \"c\"\n[[procedure]]\ntype = \"scurve_field\"\nname = \"f\"\naxis = \"outer\"\n"
      "start_deg = 0.0\nstep_deg = 0.0004\ncount = 10\nsamples = 3\nfield_outer_deg = [0, 4]\n";
  // f sec^2(theta) x 0.0036 deg: 0.1824 px at the centre, 0.1833 px at 4 deg.
  const auto cfg = parseCampaignConfig(text, "f.toml", defaultBenchConfig());
  ASSERT_FALSE(cfg);
  EXPECT_THAT(cfg.error().message, HasSubstr("scan of \"f\" at field point 1 (0 deg) span 0.182 px"));
  EXPECT_THAT(cfg.error().message, HasSubstr("scan of \"f\" at field point 2 (4 deg) span 0.183 px"));
}

TEST(PlanSanity, PlanBeyondAWeekIsWarnedAbout) {
  const std::string text =
      "[campaign]\nname = \"c\"\n[sampling]\nmax_frames_per_position = 100000\n"
      "[[procedure]]\ntype = \"scurve\"\naxis = \"outer\"\nstart_deg = 0.0\nstep_deg = "
      "0.0004\ncount = 1000\nsamples = 5000\n";
  const auto cfg = parseCampaignConfig(text, "long.toml", defaultBenchConfig());
  ASSERT_TRUE(cfg) << cfg.error().message;
  const auto plan = expandPlan(*cfg, defaultBenchConfig());
  ASSERT_TRUE(plan);
  // 1000 positions x 5001 frames at 5 Hz: 11.6 days.
  const auto warnings = planWarnings(*plan, defaultBenchConfig());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_THAT(warnings[0], HasSubstr("the plan is estimated to take 278 h"));
  EXPECT_THAT(warnings[0], HasSubstr("(11.6 days), more than 7 days"));

  const auto ordinary = parseCampaignConfig(scurve("", 150), "ok.toml", defaultBenchConfig());
  ASSERT_TRUE(ordinary);
  EXPECT_TRUE(planWarnings(*expandPlan(*ordinary, defaultBenchConfig()), defaultBenchConfig()).empty());
}

}  // namespace
}  // namespace sb::acq
