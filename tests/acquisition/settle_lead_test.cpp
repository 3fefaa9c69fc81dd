// The look at the frames after a passing settle test (settle_lead.h), from known answers: the
// F limits against exact quantiles, pure noise that skips nothing, a decaying
// offset in the leading frames that is skipped frame by frame as its excess becomes significant,
// and kept again once the positions that carried it have left the memory.

#include "acquisition/settle_lead.h"

#include <gtest/gtest.h>

#include <limits>
#include <random>
#include <vector>

namespace sb::acq {
namespace {

TEST(FRatioLimit, MatchesTheExactQuantiles) {
  // Exact F quantiles (the regularized incomplete beta function, inverted by bisection) at the
  // normal's probability of z; the approximation is within 1 % for a numerator of 3 or more.
  const auto near = [](double value, double exact) { EXPECT_NEAR(value, exact, 0.01 * exact); };
  near(fRatioLimit(10, 20, 1.6449), 2.3479);    // 95 %
  near(fRatioLimit(10, 20, 2.3263), 3.3682);    // 99 %
  near(fRatioLimit(3, 27, 2.276), 4.4589);      // the skip limit at 3 positions of 20 samples
  near(fRatioLimit(40, 360, 2.276), 1.6319);    // ... at 40
  near(fRatioLimit(200, 1800, 2.276), 1.2585);  // ... at 200
  near(fRatioLimit(10, 90, 1.386), 1.7442);     // the keep limit at 10
  near(fRatioLimit(10, 1e9, 1.96), 2.0483);     // a known denominator: chi-square(10) / 10, 97.5 %
  near(fRatioLimit(10, 20, -1.6449), 0.3605);   // 5 %: the lower root
  EXPECT_GT(fRatioLimit(0, 20, 2.0), 1e300);
  EXPECT_GT(fRatioLimit(10, 0, 2.0), 1e300);
}

// A position's frames from the passing window's start: noise of `sigma` on both axes about a
// fixed centroid, plus `offsets[j]` px on x at frame j.
std::vector<db::SampleRecord> position(std::mt19937_64& rng, int frames, double sigma,
                                       const std::vector<double>& offsets) {
  std::normal_distribution<double> noise(0.0, sigma);
  std::vector<db::SampleRecord> out(static_cast<std::size_t>(frames));
  for (int j = 0; j < frames; ++j) {
    auto& s = out[static_cast<std::size_t>(j)];
    s.index = j;
    s.xPx = 512.3 + noise(rng) +
            (j < static_cast<int>(offsets.size()) ? offsets[static_cast<std::size_t>(j)] : 0.0);
    s.yPx = 500.7 + noise(rng);
  }
  return out;
}

SettleLeadSettings settings(int memory = 200) {
  SettleLeadSettings s;
  s.indices = 12;
  s.memory = memory;
  s.skipZ = 1.5;
  s.keepZ = 1.0;
  return s;
}

TEST(SettleLeadLearner, PureNoiseSkipsNothingAndItsRatioIsOne) {
  std::mt19937_64 rng(20261217);
  SettleLeadLearner learner(settings());
  int skippedPositions = 0;
  for (int p = 0; p < 200; ++p) {
    const auto frames = position(rng, 20, 0.004, {});
    learner.learn({}, frames);
    skippedPositions += learner.leadFrames() > 0 ? 1 : 0;
  }
  EXPECT_EQ(learner.positions(), 200);
  EXPECT_EQ(learner.leadFrames(), 0);
  EXPECT_LE(skippedPositions, 10);  // a false alarm clears: it costs a frame at a few positions
  for (int j = 0; j < 10; ++j) {
    const auto e = learner.excessAt(j);
    ASSERT_TRUE(e) << j;
    EXPECT_EQ(e->positions, 200);
    // Each axis at the z whose larger of two is at the settings' z (1.5 and 1): 1.8253 and 1.386.
    EXPECT_NEAR(e->skipLimit, fRatioLimit(200, 200 * 9, 1.8253), 1e-3);
    EXPECT_NEAR(e->keepLimit, fRatioLimit(200, 200 * 9, 1.386), 1e-3);
    EXPECT_NEAR(e->ratio, 1.0, 0.3) << j;  // max of two axes of chi-square(200)/200: sd 0.1
  }
  // Frames 10 on are in the reference half of a 20-sample position: not judged.
  EXPECT_FALSE(learner.excessAt(10));
}

// What the runner hands over at a position: the frames the learner's lead drops, then the samples.
void learnPosition(SettleLeadLearner& learner, std::mt19937_64& rng, double sigma,
                   const std::vector<double>& offsets) {
  const auto lead = static_cast<std::size_t>(learner.leadFrames());
  const auto frames = position(rng, static_cast<int>(lead) + 20, sigma, offsets);
  learner.learn(std::span(frames).first(lead), std::span(frames).subspan(lead));
}

TEST(SettleLeadLearner, ADecayingOffsetIsSkippedFrameByFrameAsItsExcessBecomesSignificant) {
  // 5 and 2 noise of offset on the first two frames: excesses of 25 and 4 noise variances.
  std::mt19937_64 rng(7);
  SettleLeadLearner learner(settings());
  const double sigma = 0.004;
  std::vector<int> leadAt;
  for (int p = 0; p < 200; ++p) {
    learnPosition(learner, rng, sigma, {5 * sigma, -2 * sigma});
    leadAt.push_back(learner.leadFrames());
  }
  EXPECT_EQ(leadAt[1], 0);  // fewer than kMinimumPositions decide nothing
  EXPECT_GE(leadAt[2], 1);  // 25 noise variances: the third position settles it
  EXPECT_EQ(leadAt.back(), 2);
  const auto first = learner.excessAt(0);
  const auto second = learner.excessAt(1);
  const auto third = learner.excessAt(2);
  ASSERT_TRUE(first && second && third);
  EXPECT_NEAR(first->ratio, 26.0, 4.0);  // 1 + 25, both judged against the same reference
  EXPECT_NEAR(second->ratio, 5.0, 1.0);
  EXPECT_GT(second->ratio, second->keepLimit);
  EXPECT_LT(third->ratio, third->skipLimit);
}

TEST(SettleLeadLearner, AFrameIsKeptAgainOnceTheRingingPositionsLeaveTheMemory) {
  std::mt19937_64 rng(11);
  SettleLeadLearner learner(settings(40));
  const double sigma = 0.004;
  for (int p = 0; p < 40; ++p) learnPosition(learner, rng, sigma, {4 * sigma});
  ASSERT_EQ(learner.leadFrames(), 1);
  // A memory of 40 still holding two ringing positions of 16 noise variances each is over the
  // keep limit (1 + 32 / 40 against 1.33): the frame stays skipped for some 38 clean positions.
  for (int p = 0; p < 30; ++p) learnPosition(learner, rng, sigma, {});
  EXPECT_GE(learner.leadFrames(), 1);
  for (int p = 0; p < 90; ++p) learnPosition(learner, rng, sigma, {});
  EXPECT_EQ(learner.leadFrames(), 0);
}

TEST(SettleLeadLearner, TheMinimumHoldsAndFramesPastItAreJudgedToo) {
  // Test frames not kept (minimum 6): a ringing that outlasts the window as well skips frame 6.
  std::mt19937_64 rng(3);
  SettleLeadSettings s = settings();
  s.minimum = 6;
  SettleLeadLearner learner(s);
  EXPECT_EQ(learner.leadFrames(), 6);
  const double sigma = 0.004;
  const std::vector<double> offsets{40 * sigma, 20 * sigma, 10 * sigma, 8 * sigma,
                                    6 * sigma,  5 * sigma,  4 * sigma};
  for (int p = 0; p < 30; ++p) learnPosition(learner, rng, sigma, offsets);
  EXPECT_EQ(learner.leadFrames(), 7);
}

TEST(SettleLeadLearner, OneWildFrameSkipsNothingTwoDo) {
  // 20 quiet positions, then one whose first frame is 30 noise off: the pooled ratio at frame 0
  // is far over the skip limit, without that position it is not. A second such position skips it.
  std::mt19937_64 rng(13);
  SettleLeadLearner learner(settings());
  const double sigma = 0.004;
  for (int p = 0; p < 20; ++p) learnPosition(learner, rng, sigma, {});
  learnPosition(learner, rng, sigma, {30 * sigma});
  const auto one = learner.excessAt(0);
  ASSERT_TRUE(one);
  EXPECT_GT(one->ratio, 30.0);  // 1 + 900 / 1.1 / 21
  EXPECT_GT(one->ratio, one->skipLimit);
  EXPECT_LT(one->ratioWithoutLargest, one->skipLimitWithoutLargest);
  EXPECT_EQ(learner.leadFrames(), 0);
  learnPosition(learner, rng, sigma, {-30 * sigma});
  EXPECT_EQ(learner.leadFrames(), 1);
}

TEST(SettleLeadLearner, OneWildFrameDoesNotHoldAFrameSkipped) {
  // A burst of ringing at the first 5 positions skips frame 0; a wild frame at position 30 would
  // hold its pooled ratio over the keep limit until it left the memory (position 80). Without it
  // the ratio is under its limit once the burst has left (positions 50 .. 54): kept again then.
  std::mt19937_64 rng(17);
  SettleLeadLearner learner(settings(50));
  const double sigma = 0.004;
  for (int p = 0; p < 5; ++p) learnPosition(learner, rng, sigma, {6 * sigma});
  ASSERT_EQ(learner.leadFrames(), 1);
  for (int p = 5; p < 30; ++p) learnPosition(learner, rng, sigma, {});
  learnPosition(learner, rng, sigma, {30 * sigma});
  for (int p = 31; p < 50; ++p) learnPosition(learner, rng, sigma, {});
  EXPECT_EQ(learner.leadFrames(), 1);  // the burst is still in the memory
  for (int p = 50; p < 65; ++p) learnPosition(learner, rng, sigma, {});
  const auto e = learner.excessAt(0);
  ASSERT_TRUE(e);
  EXPECT_GT(e->ratio, e->keepLimit);  // the wild frame is
  EXPECT_EQ(learner.leadFrames(), 0);
}

TEST(SettleLeadLearner, PositionsTooShortOrWithoutSpreadTeachNothing) {
  std::mt19937_64 rng(5);
  SettleLeadLearner learner(settings());
  for (int p = 0; p < 20; ++p) {
    const auto frames = position(rng, static_cast<int>(SettleLeadLearner::kMinimumSamples) - 1, 0.004, {0.1});
    learner.learn({}, frames);
  }
  EXPECT_EQ(learner.positions(), 0);
  std::vector<db::SampleRecord> still(20);  // a frozen centroid: no noise to judge against
  learner.learn({}, still);
  EXPECT_EQ(learner.positions(), 0);
  auto wild = position(rng, 20, 0.004, {});
  wild[3].yPx = std::numeric_limits<double>::quiet_NaN();
  learner.learn({}, wild);
  wild[3].yPx = std::numeric_limits<double>::infinity();
  learner.learn({}, wild);
  EXPECT_EQ(learner.positions(), 0);
  EXPECT_EQ(learner.leadFrames(), 0);
  EXPECT_FALSE(learner.excessAt(0));
}

}  // namespace
}  // namespace sb::acq
