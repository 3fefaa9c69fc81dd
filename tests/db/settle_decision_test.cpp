// The adaptive settle decision of a position (migration 5, position_settling): written with its
// position, read back by position id, replaced with it when a failed position is measured again,
// refused when not finite; a position without one (fixed settling) has no row.

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "db/session_writer.h"
#include "db/store.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::patternBatch;

using Fixture = testing::SessionStoreFixture;

TEST(SettleDecision, WrittenWithItsPositionAndReadBackByPositionId) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE(writer) << writer.error().describe();
  PositionBatch capped = patternBatch(f.sequence, 0);
  capped.settle = SettleDecisionRecord{SettleOutcome::Capped, 16, 3'240'000'000, 1.52, 0.0035};
  PositionBatch first = patternBatch(f.sequence, 1);
  first.settle =
      SettleDecisionRecord{SettleOutcome::NoNoiseEstimate, 15, 3'120'000'000, std::nullopt, std::nullopt};
  ASSERT_TRUE((*writer)->writePosition(capped));
  ASSERT_TRUE((*writer)->writePosition(first));
  ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, 2)));  // fixed settling: none
  ASSERT_TRUE((*writer)->close());

  const auto decisions = f.store.settleDecisions(f.session);
  ASSERT_TRUE(decisions) << decisions.error().describe();
  ASSERT_EQ(decisions->size(), 2u);
  const auto sequences = f.store.sequences(f.session);
  ASSERT_TRUE(sequences);
  const auto& positions = sequences->front().positions;
  EXPECT_EQ(decisions->at(positions[0].position.id), *capped.settle);
  EXPECT_EQ(decisions->at(positions[1].position.id), *first.settle);
  EXPECT_EQ(decisions->count(positions[2].position.id), 0u);
}

TEST(SettleDecision, AFailedPositionMeasuredAgainKeepsOnlyTheNewDecision) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE(writer);
  PositionBatch failed;
  failed.position.sequenceId = f.sequence;
  failed.position.ordinal = 0;
  failed.position.status = PositionStatus::Failed;
  ASSERT_TRUE((*writer)->writePosition(failed));
  PositionBatch again = patternBatch(f.sequence, 0);
  again.settle = SettleDecisionRecord{SettleOutcome::Settled, 2, 400'000'000, 0.7, 0.0036};
  ASSERT_TRUE((*writer)->writePosition(again));
  ASSERT_TRUE((*writer)->close());
  const auto decisions = f.store.settleDecisions(f.session);
  ASSERT_TRUE(decisions);
  ASSERT_EQ(decisions->size(), 1u);
  EXPECT_EQ(decisions->begin()->second, *again.settle);
}

TEST(SettleDecision, ANonFiniteStatisticIsRefusedAndNothingQueued) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE(writer);
  PositionBatch bad = patternBatch(f.sequence, 0);
  bad.settle =
      SettleDecisionRecord{SettleOutcome::Settled, 2, 1, std::numeric_limits<double>::quiet_NaN(), 0.1};
  const auto s = (*writer)->writePosition(bad);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, Errc::InvalidArgument);
  EXPECT_NE(s.error().message.find("settle decision: statistic or noise is not finite"), std::string::npos);
}

}  // namespace
}  // namespace sb::db
