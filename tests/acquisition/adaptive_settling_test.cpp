// Adaptive settling: the [settling] keys of each mode, the drift test's score built from a known
// answer, and the duration estimate of both modes.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "acquisition/bench_config.h"
#include "acquisition/campaign_config.h"
#include "acquisition/plan.h"
#include "acquisition/position_sampler.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;

std::string campaign(const std::string& settling) {
  return "[campaign]\nname = \"c\"\n[settling]\n" + settling +
         "[[procedure]]\ntype = \"scurve\"\nname = \"x\"\naxis = \"outer\"\nstart_deg = 0.0\n"
         "step_deg = 0.0004\ncount = 150\nsamples = 20\napproach = \"direct\"\n";
}

TEST(AdaptiveSettlingConfig, FixedStaysTheDefaultAndExistingFilesKeepTheirMeaning) {
  const auto cfg = parseCampaignConfig(campaign("extra_settle_ms = 500\n"), "c.toml", defaultBenchConfig());
  ASSERT_TRUE(cfg) << cfg.error().message;
  EXPECT_EQ(cfg->settling.mode, SettleMode::Fixed);
  EXPECT_EQ(cfg->settling.extraSettle.count(), 500);
}

TEST(AdaptiveSettlingConfig, AdaptiveKeysAreRead) {
  const auto cfg = parseCampaignConfig(
      campaign("mode = \"adaptive\"\nwindow_frames = 4\ndrift_fraction = 0.3\nmax_variance_ratio = 3.0\n"
               "noise_positions = 5\nmax_settle_ms = 2000\nkeep_test_frames = false\n"),
      "c.toml", defaultBenchConfig());
  ASSERT_TRUE(cfg) << cfg.error().message;
  const AdaptiveSettling& a = cfg->settling.adaptive;
  EXPECT_EQ(cfg->settling.mode, SettleMode::Adaptive);
  EXPECT_EQ(a.windowFrames, 4);
  EXPECT_EQ(a.driftFraction, 0.3);
  EXPECT_EQ(a.maxVarianceRatio, 3.0);
  EXPECT_EQ(a.noisePositions, 5);
  EXPECT_EQ(a.maxSettle.count(), 2000);
  EXPECT_FALSE(a.keepTestFrames);
  // The defaults (docs/configuration.md): loose limits, the look back catching what they let pass.
  const AdaptiveSettling defaults;
  EXPECT_TRUE(defaults.keepTestFrames);
  EXPECT_EQ(defaults.windowFrames, 3);
  EXPECT_EQ(defaults.driftFraction, 2.0);
  EXPECT_EQ(defaults.maxVarianceRatio, 5.0);
  EXPECT_EQ(defaults.noisePositions, 10);
  EXPECT_EQ(defaults.maxSettle.count(), 3000);
  const auto plain = parseCampaignConfig(campaign("mode = \"adaptive\"\n"), "c.toml", defaultBenchConfig());
  ASSERT_TRUE(plain) << plain.error().message;
  EXPECT_EQ(plain->settling.adaptive, defaults);
}

TEST(AdaptiveSettlingConfig, EachModesKeysOnlyWithIt) {
  const auto bench = defaultBenchConfig();
  const auto a =
      parseCampaignConfig(campaign("mode = \"adaptive\"\nextra_settle_ms = 500\n"), "c.toml", bench);
  ASSERT_FALSE(a);
  EXPECT_THAT(a.error().message,
              HasSubstr("c.toml:5: settling.extra_settle_ms = 500 is the fixed mode's wait"));
  const auto f = parseCampaignConfig(campaign("max_settle_ms = 900\n"), "c.toml", bench);
  ASSERT_FALSE(f);
  EXPECT_THAT(f.error().message,
              HasSubstr("settling.max_settle_ms = 900 applies to mode = \"adaptive\" only"));
  const auto m = parseCampaignConfig(campaign("mode = \"smart\"\n"), "c.toml", bench);
  ASSERT_FALSE(m);
  EXPECT_THAT(m.error().message, HasSubstr("settling.mode = \"smart\" is not one of"));
  const auto w = parseCampaignConfig(campaign("mode = \"adaptive\"\nwindow_frames = 1\n"), "c.toml", bench);
  ASSERT_FALSE(w);
  EXPECT_THAT(w.error().message, HasSubstr("settling.window_frames = 1"));
  const auto k = parseCampaignConfig(campaign("keep_test_frames = false\n"), "c.toml", bench);
  ASSERT_FALSE(k);
  EXPECT_THAT(k.error().message,
              HasSubstr("settling.keep_test_frames = false applies to mode = \"adaptive\" only"));
}

std::vector<db::SampleRecord> frames(const std::vector<double>& x, double y = 100.0) {
  std::vector<db::SampleRecord> out;
  for (const double v : x) {
    db::SampleRecord s;
    s.xPx = v;
    s.yPx = y;
    out.push_back(s);
  }
  return out;
}

TEST(AdaptiveSettlingScore, DriftOfTheMeansAgainstTheNoiseIsTheKnownRatio) {
  AdaptiveSettling test;
  test.windowFrames = 2;
  test.driftFraction = 0.5;
  test.maxVarianceRatio = 1000.0;  // the drift alone decides here
  // Older half mean 10.0, newer 10.004: drift 0.004 px against 0.5 x 0.004 px -> 2.
  const auto score = settleScore(frames({10.0, 10.0, 10.004, 10.004}), test, 0.004);
  ASSERT_TRUE(score);
  EXPECT_NEAR(*score, 2.0, 1e-9);
  // Only the last 2W frames count: a large excursion before them is forgotten.
  EXPECT_NEAR(*settleScore(frames({50.0, 10.0, 10.0, 10.0, 10.0}), test, 0.004), 0.0, 1e-12);
  EXPECT_FALSE(settleScore(frames({10.0, 10.0, 10.0}), test, 0.004));  // fewer than 2W
  EXPECT_FALSE(settleScore(frames({10.0, 10.0, 10.0, 10.0}), test, 0.0));
}

TEST(AdaptiveSettlingScore, ASpreadWithAStillMeanIsCaughtByTheVarianceRatio) {
  // An oscillation whose halves average alike: variance 4/3 x 0.01^2 against 2 x 0.005^2 -> 2.67.
  AdaptiveSettling test;
  test.windowFrames = 2;
  test.maxVarianceRatio = 2.0;
  const auto score = settleScore(frames({10.01, 9.99, 9.99, 10.01}), test, 0.005);
  ASSERT_TRUE(score);
  EXPECT_NEAR(*score, (4.0 * 0.0001 / 3.0) / (2.0 * 0.005 * 0.005), 1e-9);
}

TEST(AdaptiveSettlingEstimate, BothModesFromOnePlan) {
  const BenchConfig bench = defaultBenchConfig();  // 5 Hz
  auto cfg = parseCampaignConfig(campaign("extra_settle_ms = 500\n"), "c.toml", bench);
  ASSERT_TRUE(cfg);
  const auto plan = expandPlan(*cfg, bench);
  ASSERT_TRUE(plan) << plan.error().message;
  EXPECT_NEAR(estimateDuration(*plan, bench).settling.count(), 150 * 0.5, 1e-9);
  SettlingPolicy adaptive = cfg->settling;
  adaptive.mode = SettleMode::Adaptive;
  // 20 samples hold the 2 x 3 test frames: only the first position (no noise estimate) waits its cap.
  EXPECT_NEAR(estimateDuration(*plan, bench, adaptive).settling.count(), 3.0, 1e-9);
  adaptive.adaptive.windowFrames = 15;  // 30 test frames: 10 beyond the samples, 2 s at 5 Hz
  EXPECT_NEAR(estimateDuration(*plan, bench, adaptive).settling.count(), 3.0 + 149 * 10 * 0.2, 1e-9);
  adaptive.adaptive.windowFrames = 3;  // test frames not kept: all 6 come before the samples
  adaptive.adaptive.keepTestFrames = false;
  EXPECT_NEAR(estimateDuration(*plan, bench, adaptive).settling.count(), 3.0 + 149 * 6 * 0.2, 1e-9);
  const std::string text = describePlan(*plan, bench);
  EXPECT_THAT(text, HasSubstr("Settling: fixed, +500 ms after in position"));
  EXPECT_THAT(text, HasSubstr("Settling modes: fixed (+500 ms) "));
  EXPECT_THAT(text, HasSubstr("if every one waits the 3000 ms cap"));
}

}  // namespace
}  // namespace sb::acq
