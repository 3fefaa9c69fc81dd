// Through the program: the same campaign on the embedded simulated bench (the bench file's seed)
// gives the same session to the bit, run after run: every position's record, every sample and
// every clock estimate stored. A speed-up of the reading path must keep it so (docs/figures.md,
// "Cost of a reading on simulated time").

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

struct StoredSession {
  std::vector<db::PositionRecord> positions;
  std::vector<std::vector<db::SampleRecord>> samples;
  std::vector<std::optional<db::ClockEstimateRecord>> clocks;
};

StoredSession read(const std::filesystem::path& file) {
  StoredSession s;
  auto store = db::Store::openReadOnly(file);
  if (!store) {
    ADD_FAILURE() << store.error().message;
    return s;
  }
  const auto sequences = store->sequences(1);
  if (!sequences) {
    ADD_FAILURE() << sequences.error().message;
    return s;
  }
  for (const auto& sequence : *sequences) {
    for (const auto& p : sequence.positions) {
      s.positions.push_back(p.position.record);
      auto samples = store->samples(p.position.id);
      auto clock = store->lastClockEstimate(p.position.id);
      EXPECT_TRUE(samples && clock);
      s.samples.push_back(samples ? *samples : std::vector<db::SampleRecord>{});
      s.clocks.push_back(clock ? *clock : std::nullopt);
    }
  }
  return s;
}

TEST(ReproducibleSessionProgram, TheSameSeedGivesTheSameStoredSessionToTheBit) {
  Workdir dir;
  const auto campaign = (sourceDir() / "configs" / "campaigns" / "scurve-center-x.toml").string();
  for (const char* db : {"a.sqlite", "b.sqlite"}) {
    const auto r = runProgram(dir, {"run", campaign, "--db", db, "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
  }
  const StoredSession a = read(dir.file("a.sqlite"));
  const StoredSession b = read(dir.file("b.sqlite"));
  ASSERT_EQ(a.positions.size(), 150u);
  ASSERT_EQ(b.positions.size(), a.positions.size());
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    const db::PositionRecord& pa = a.positions[i];
    const db::PositionRecord& pb = b.positions[i];
    EXPECT_EQ(pa.readbackOuterDeg, pb.readbackOuterDeg) << "position " << i;
    EXPECT_EQ(pa.readbackInnerDeg, pb.readbackInnerDeg) << "position " << i;
    EXPECT_EQ(pa.settleTimeNs, pb.settleTimeNs) << "position " << i;
    EXPECT_EQ(pa.startedHostNs, pb.startedHostNs) << "position " << i;
    EXPECT_EQ(pa.finishedHostNs, pb.finishedHostNs) << "position " << i;
    EXPECT_EQ(pa.attempts, pb.attempts) << "position " << i;
    ASSERT_EQ(a.samples[i].size(), 20u) << "position " << i;
    EXPECT_EQ(a.samples[i], b.samples[i]) << "position " << i;
    ASSERT_TRUE(a.clocks[i].has_value()) << "position " << i;
    EXPECT_EQ(a.clocks[i], b.clocks[i]) << "position " << i;
  }
}

}  // namespace
}  // namespace sb::testing
