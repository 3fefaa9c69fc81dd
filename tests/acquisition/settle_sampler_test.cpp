// The sampler's adaptive settle with a lead (SettleRequest::leadFrames), against the fake sensor's
// known timeline: a still star, a star list every 200 ms (exposure 140 ms, 2 ms latency), the
// settle instant at 10 s. Frame 50 began at 10 s, but the clock is not estimated yet and the
// conservative bound puts its start before the instant: it is discarded as early. The test's
// 2W = 6 frames are 51 .. 56 and pass at once; the samples start `lead` valid frames after 51.

#include <gtest/gtest.h>

#include <set>
#include <vector>

#include "acquisition/position_sampler.h"
#include "support/fake_instruments.h"

namespace sb::testing {
namespace {

using namespace std::chrono_literals;

struct Settled {
  std::int64_t framesLookedAt = 0;
  std::int64_t waitedMs = 0;
  std::vector<std::uint32_t> kept, dropped, windows;
  int rejected = 0;
  std::string fault;
};

Settled settle(int lead, int wanted, const std::set<std::uint32_t>& starless = {}, bool keepTestFrames = true,
               int maxFrames = 100) {
  FakeBench bench;
  bench.sensor.windows = true;
  bench.sensor.mutate = [&](devices::StarList& list) {
    if (starless.count(list.frameCounter) != 0) list.stars.clear();
  };
  bench.clock.sleepUntil(devices::Nanos(10s));
  acq::SamplerSettings settings;
  settings.validation.maxFramesPerPosition = maxFrames;
  acq::PositionSampler sampler(bench.sensor, bench.clock, settings);
  acq::SettleRequest request;
  request.test.windowFrames = 3;
  request.test.keepTestFrames = keepTestFrames;
  request.inPosition = bench.clock.now();
  request.noisePx = 0.01;
  request.leadFrames = lead;
  db::PositionBatch batch;
  const auto decision = sampler.collectSettled(wanted, bench.clock.now(), request, "scan position 7", batch);
  Settled out;
  if (!decision) {
    out.fault = decision.error().error.message;
    return out;
  }
  EXPECT_EQ(decision->outcome, db::SettleOutcome::Settled);
  out.framesLookedAt = decision->framesLookedAt;
  out.waitedMs = decision->waitedNs / 1'000'000;
  for (const auto& s : batch.samples) out.kept.push_back(s.frameCounter);
  for (const auto& s : sampler.droppedLead()) out.dropped.push_back(s.frameCounter);
  for (const auto& w : batch.windows) out.windows.push_back(w.frameCounter);
  for (std::size_t i = 0; i < batch.samples.size(); ++i)
    EXPECT_EQ(batch.samples[i].index, static_cast<std::int64_t>(i));
  out.rejected = sampler.rejectedCount();
  return out;
}

using Frames = std::vector<std::uint32_t>;

TEST(SettleLead, NoLeadKeepsTheWholePassingWindow) {
  const Settled s = settle(0, 5);
  EXPECT_EQ(s.kept, (Frames{51, 52, 53, 54, 55, 56}));
  EXPECT_TRUE(s.dropped.empty());
  EXPECT_EQ(s.windows, s.kept);
  EXPECT_EQ(s.framesLookedAt, 1);  // frame 50, early
  EXPECT_EQ(s.waitedMs, 202);      // frame 51's exposure began 10.202 s
}

TEST(SettleLead, ALeadInsideTheWindowDropsItsFirstFrames) {
  const Settled s = settle(3, 5);
  EXPECT_EQ(s.dropped, (Frames{51, 52, 53}));
  EXPECT_EQ(s.kept, (Frames{54, 55, 56, 57, 58}));
  EXPECT_EQ(s.windows, s.kept);
  EXPECT_EQ(s.framesLookedAt, 4);
  EXPECT_EQ(s.waitedMs, 802);
}

TEST(SettleLead, ALeadPastTheWindowSkipsFramesAfterItToo) {
  for (const int lead : {6, 9}) {
    const Settled s = settle(lead, 5);
    Frames dropped, kept;
    for (int k = 51; k < 51 + lead; ++k) dropped.push_back(static_cast<std::uint32_t>(k));
    for (int k = 51 + lead; k < 56 + lead; ++k) kept.push_back(static_cast<std::uint32_t>(k));
    EXPECT_EQ(s.dropped, dropped) << lead;
    EXPECT_EQ(s.kept, kept) << lead;
    EXPECT_EQ(s.windows, kept) << lead;  // a skipped frame's window goes with it
    EXPECT_EQ(s.framesLookedAt, 1 + lead) << lead;
    EXPECT_EQ(s.waitedMs, 202 + 200 * lead) << lead;
  }
}

TEST(SettleLead, RejectedFramesWhileSkippingAreLookedAtAndNotCounted) {
  // The lead counts valid frames: 57 and 58 have no star, so the skipping ends at 61.
  const Settled s = settle(9, 5, {57, 58});
  EXPECT_EQ(s.dropped, (Frames{51, 52, 53, 54, 55, 56, 59, 60, 61}));
  EXPECT_EQ(s.kept, (Frames{62, 63, 64, 65, 66}));
  EXPECT_EQ(s.framesLookedAt, 12);
  EXPECT_EQ(s.rejected, 2);
}

TEST(SettleLead, NotKeepingTheTestFramesIsALeadOfTheWindowAtLeast) {
  const Settled s = settle(0, 5, {}, false);
  EXPECT_EQ(s.dropped, (Frames{51, 52, 53, 54, 55, 56}));
  EXPECT_EQ(s.kept, (Frames{57, 58, 59, 60, 61}));
  EXPECT_EQ(settle(8, 5, {}, false).kept, (Frames{59, 60, 61, 62, 63}));
}

TEST(SettleLead, SkippingHasAFrameBoundOfItsOwn) {
  // Lead 12: six frames to skip after the window, and 57 .. 61 have no star: the 8-frame bound
  // is reached while skipping, and the fault names the position.
  const Settled s = settle(12, 5, {57, 58, 59, 60, 61}, true, 8);
  EXPECT_NE(s.fault.find("at scan position 7"), std::string::npos) << s.fault;
  EXPECT_NE(s.fault.find("in 8 frames"), std::string::npos) << s.fault;
}

}  // namespace
}  // namespace sb::testing
