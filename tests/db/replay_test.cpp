#include "db/replay.h"

#include <gtest/gtest.h>

#include <random>

#include "db/session_writer.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::patternBatch;
using testing::TempDir;

TEST(Replay, YieldsTheLiveStatisticsOfCompletePositionsPerSequence) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  auto store = Store::open(path);
  const SessionId session = *store->createSession(exampleSession());
  const SequenceId outer = *store->addSequence({session, 0, "scurve_outer", "outer", R"({"step_deg":0.5})"});
  const SequenceId inner = *store->addSequence({session, 1, "scurve_inner", "inner", "{}"});

  // A known S-curve: x = 511.5 + A sin(2 pi k / 10) plus seeded noise, as a live run would see it.
  std::mt19937 random(7);
  std::normal_distribution<double> noise(0.0, 0.0036);
  std::vector<SampleStats> live;
  auto writer = SessionWriter::open(path, session);
  for (int k = 0; k < 10; ++k) {
    PositionBatch batch = patternBatch(outer, k);
    for (SampleRecord& s : batch.samples) {
      s.xPx = 511.5 + 0.062 * std::sin(2.0 * 3.14159265358979 * k / 10.0) + noise(random);
      s.yPx = 511.5 + noise(random);
    }
    live.push_back(summarize(batch.samples));
    ASSERT_TRUE((*writer)->writePosition(batch));
  }
  PositionBatch failed = patternBatch(outer, 10, 2);
  failed.position.status = PositionStatus::Failed;
  ASSERT_TRUE((*writer)->writePosition(failed));
  ASSERT_TRUE((*writer)->writePosition(patternBatch(inner, 0, 5)));
  ASSERT_TRUE((*writer)->close());

  auto sequences = replay(*store, session);
  ASSERT_TRUE(sequences) << sequences.error().describe();
  ASSERT_EQ(sequences->size(), 2u);
  const ReplaySequence& first = (*sequences)[0];
  EXPECT_EQ(first.procedureName, "scurve_outer");
  EXPECT_EQ(first.scannedAxis, "outer");
  EXPECT_EQ(first.parametersJson, R"({"step_deg":0.5})");
  ASSERT_EQ(first.points.size(), 10u);  // the failed position is left out
  for (int k = 0; k < 10; ++k) {
    const ReplayPoint& point = first.points[k];
    EXPECT_EQ(point.positionOrdinal, k);
    EXPECT_DOUBLE_EQ(point.commandedOuterDeg, -5.0 + 0.5 * k);
    // Bit-identical to the live path's numbers.
    EXPECT_EQ(point.stats.meanXPx, live[k].meanXPx);
    EXPECT_EQ(point.stats.stdXPx, live[k].stdXPx);
    EXPECT_EQ(point.stats.meanYPx, live[k].meanYPx);
    EXPECT_EQ(point.stats.count, 20u);
  }
  EXPECT_EQ((*sequences)[1].points.size(), 1u);
  EXPECT_EQ((*sequences)[1].points[0].stats.count, 5u);
}

TEST(Replay, UnknownSessionIsNotFound) {
  TempDir dir;
  auto store = Store::open(dir.file("bench.db"));
  auto result = replay(*store, 4);
  ASSERT_FALSE(result);
  EXPECT_EQ(result.error().code, Errc::NotFound);
}

}  // namespace
}  // namespace sb::db
