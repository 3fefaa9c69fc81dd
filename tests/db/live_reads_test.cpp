// The store's reads for a live view (Store::positionsSince, progress, sequenceRecords) on a
// session written from a known pattern: stored order, paging, statistics, counts, the latest
// link counters, and the errors for a missing session and bad arguments.

#include <gtest/gtest.h>

#include "db/db_test_support.h"
#include "db/session_writer.h"
#include "db/store.h"

namespace sb::db {
namespace {

using testing::patternBatch;

TEST(LiveReads, PositionsInStoredOrderWithTheirStatisticsAndTheProgress) {
  testing::TempDir dir;
  const auto path = dir.file("store.sqlite");
  auto store = Store::open(path);
  ASSERT_TRUE(store);
  auto session = store->createSession(testing::exampleSession());
  ASSERT_TRUE(session);
  auto first = store->addSequence({*session, 0, "scurve_outer", "outer", "{}"});
  auto second = store->addSequence({*session, 1, "scurve_inner", "inner", "{}"});
  ASSERT_TRUE(first && second);
  {
    auto writer = SessionWriter::open(path, *session);
    ASSERT_TRUE(writer);
    // Stored order is not plan order: the second sequence's position 0 comes between.
    ASSERT_TRUE((*writer)->writePosition(patternBatch(*first, 0, 4)));
    PositionBatch other = patternBatch(*second, 0, 3);
    LinkCountersRecord older;
    older.bytesReceived = 10;
    other.linkCounters.push_back(older);
    ASSERT_TRUE((*writer)->writePosition(std::move(other)));
    PositionBatch failed = patternBatch(*first, 1, 0);
    failed.position.status = PositionStatus::Failed;
    failed.events.push_back({0, Severity::Error, "timeout", "sensor", "no frame", EventAction::Repeated});
    LinkCountersRecord newer;
    newer.bytesReceived = 20;
    failed.linkCounters.push_back(newer);
    ASSERT_TRUE((*writer)->writePosition(std::move(failed)));
    ASSERT_TRUE((*writer)->close());
  }
  auto reader = Store::openReadOnly(path);
  ASSERT_TRUE(reader);
  auto all = reader->positionsSince(*session, 0, 100);
  ASSERT_TRUE(all) << all.error().message;
  ASSERT_EQ(all->size(), 3u);
  EXPECT_EQ((*all)[0].index, 0);
  EXPECT_EQ((*all)[1].sequenceOrdinal, 1);
  EXPECT_EQ((*all)[1].position.record.sequenceId, *second);
  EXPECT_EQ((*all)[2].position.record.status, PositionStatus::Failed);
  EXPECT_EQ((*all)[2].stats.count, 0u);
  const SampleStats expected = summarize(patternBatch(*first, 0, 4).samples);
  EXPECT_EQ((*all)[0].stats.meanXPx, expected.meanXPx);
  EXPECT_EQ((*all)[0].stats.stdYPx, expected.stdYPx);
  auto page = reader->positionsSince(*session, 1, 1);
  ASSERT_TRUE(page);
  ASSERT_EQ(page->size(), 1u);
  EXPECT_EQ(page->front().index, 1);
  EXPECT_EQ(page->front().position.id, (*all)[1].position.id);
  auto none = reader->positionsSince(*session, 3, 10);
  ASSERT_TRUE(none);
  EXPECT_TRUE(none->empty());

  auto progress = reader->progress(*session);
  ASSERT_TRUE(progress) << progress.error().message;
  EXPECT_EQ(progress->positions, 3);
  EXPECT_EQ(progress->positionsComplete, 2);
  EXPECT_EQ(progress->positionsFailed, 1);
  EXPECT_EQ(progress->samples, 7);
  EXPECT_EQ(progress->firstStartedHostNs, 0);
  EXPECT_EQ(progress->lastFinishedHostNs, 3'000'000'000);  // position 1: from 1 s, 2 s long
  EXPECT_EQ(progress->errorEvents, 1);
  EXPECT_EQ(progress->warningEvents, 0);
  ASSERT_EQ(progress->linkCounters.size(), 1u);
  EXPECT_EQ(progress->linkCounters[0].bytesReceived, 20u) << "the latest snapshot of the link";

  auto sequences = reader->sequenceRecords(*session);
  ASSERT_TRUE(sequences);
  ASSERT_EQ(sequences->size(), 2u);
  EXPECT_EQ((*sequences)[1].info.scannedAxis, "inner");
}

TEST(LiveReads, AMissingSessionAndBadArgumentsAreErrorsThatSaySo) {
  testing::TempDir dir;
  auto store = Store::open(dir.file("store.sqlite"));
  ASSERT_TRUE(store);
  ASSERT_TRUE(store->createSession(testing::exampleSession()));
  auto missing = store->positionsSince(7, 0, 10);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::NotFound);
  EXPECT_NE(missing.error().message.find("no session 7"), std::string::npos);
  EXPECT_EQ(store->progress(7).error().code, Errc::NotFound);
  auto negative = store->positionsSince(1, -1, 10);
  ASSERT_FALSE(negative);
  EXPECT_EQ(negative.error().code, Errc::InvalidArgument);
  EXPECT_NE(negative.error().message.find("must be >= 0"), std::string::npos);
  auto empty = store->progress(1);
  ASSERT_TRUE(empty);
  EXPECT_EQ(empty->positions, 0);
  EXPECT_FALSE(empty->firstStartedHostNs);
  EXPECT_TRUE(empty->linkCounters.empty());
}

}  // namespace
}  // namespace sb::db
