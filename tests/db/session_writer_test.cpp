#include "db/session_writer.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <thread>

#include "db/store.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::patternBatch;
using testing::patternX;
using testing::patternY;

using Fixture = testing::SessionStoreFixture;

TEST(SessionWriter, CommitsPositionsWithEverythingInThem) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE(writer) << writer.error().describe();
  PositionBatch batch = patternBatch(f.sequence, 0);
  batch.windows.push_back(WindowRecord{7, 0, 100, 200, 3, 2, {1, 2, 3, 400, 65535, 0}});
  batch.health.push_back(HealthRecord{5, 6, -1234, 2, 1});
  batch.events.push_back(EventRecord{10, Severity::Warning, "timeout", "turntable", "no reply to AX1:POS?",
                                     EventAction::Retried});
  LinkCountersRecord counters;
  counters.framesAccepted = 20;
  counters.crcErrors = 3;
  counters.reconnects = 1;
  batch.linkCounters.push_back(counters);
  batch.clockEstimates.push_back(ClockEstimateRecord{11, 1.5e9, 12.5, 20, 800.0, true});
  ASSERT_TRUE((*writer)->writePosition(batch));
  SessionBatch loose;
  loose.events.push_back(
      EventRecord{20, Severity::Info, "session_start", "runner", "started", EventAction::None});
  ASSERT_TRUE((*writer)->writeSessionRecords(loose));
  ASSERT_TRUE((*writer)->flush());
  EXPECT_EQ((*writer)->stats().positionsCommitted, 1);
  EXPECT_EQ((*writer)->stats().samplesCommitted, 20);

  auto summary = f.store.summary(f.session);
  ASSERT_TRUE(summary) << summary.error().describe();
  EXPECT_EQ(summary->positions, 1);
  EXPECT_EQ(summary->positionsComplete, 1);
  EXPECT_EQ(summary->samples, 20);
  EXPECT_EQ(summary->rawWindows, 1);
  EXPECT_EQ(summary->healthFrames, 1);
  EXPECT_EQ(summary->linkCounterSnapshots, 1);
  EXPECT_EQ(summary->clockEstimates, 1);
  EXPECT_EQ(summary->events, 2);

  auto sequences = f.store.sequences(f.session);
  ASSERT_TRUE(sequences);
  ASSERT_EQ(sequences->size(), 1u);
  ASSERT_EQ((*sequences)[0].positions.size(), 1u);
  const PositionSummary& stored = (*sequences)[0].positions[0];
  EXPECT_EQ(stored.position.record.ordinal, 0);
  EXPECT_DOUBLE_EQ(stored.position.record.commandedOuterDeg, batch.position.commandedOuterDeg);
  EXPECT_EQ(stored.position.record.readbackOuterDeg, batch.position.readbackOuterDeg);
  EXPECT_EQ(stored.position.record.starBandHiNm, 820);
  EXPECT_EQ(stored.stats.count, 20u);

  auto samples = f.store.samples(stored.position.id);
  ASSERT_TRUE(samples);
  EXPECT_EQ(*samples, batch.samples);
  auto windows = f.store.windows(stored.position.id);
  ASSERT_TRUE(windows);
  ASSERT_EQ(windows->size(), 1u);
  EXPECT_EQ((*windows)[0], batch.windows[0]);
  auto events = f.store.events(f.session);
  ASSERT_TRUE(events);
  ASSERT_EQ(events->size(), 2u);
  EXPECT_EQ((*events)[0].event, batch.events[0]);
  EXPECT_EQ((*events)[0].positionId, stored.position.id);
  EXPECT_FALSE((*events)[1].positionId);
  ASSERT_TRUE((*writer)->close());
}

TEST(SessionWriter, PositionsOfAnySampleCountComeBackValueForValue) {
  // The samples go in several rows a statement (16, 4, then 1): counts around those sizes.
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE(writer) << writer.error().describe();
  const std::vector<int> counts = {1, 3, 4, 5, 15, 16, 17, 21, 37, 64};
  std::vector<PositionBatch> written;
  for (std::size_t i = 0; i < counts.size(); ++i) {
    written.push_back(patternBatch(f.sequence, static_cast<std::int64_t>(i), counts[i]));
    ASSERT_TRUE((*writer)->writePosition(written.back()));
  }
  ASSERT_TRUE((*writer)->close());
  EXPECT_EQ((*writer)->stats().samplesCommitted, 183);
  const auto positions = (*f.store.sequences(f.session))[0].positions;
  ASSERT_EQ(positions.size(), counts.size());
  for (const PositionSummary& p : positions) {
    const auto ordinal = static_cast<std::size_t>(p.position.record.ordinal);
    EXPECT_EQ(*f.store.samples(p.position.id), written[ordinal].samples) << counts[ordinal] << " samples";
  }
}

TEST(SessionWriter, StatisticsAreMeanAndSampleStd) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  PositionBatch batch = patternBatch(f.sequence, 3, 4);
  const double xs[] = {511.0, 511.5, 512.0, 512.5};  // mean 511.75, sample variance 5/12
  for (int i = 0; i < 4; ++i) batch.samples[i].xPx = xs[i];
  ASSERT_TRUE((*writer)->writePosition(batch));
  ASSERT_TRUE((*writer)->flush());
  const auto stats = (*f.store.sequences(f.session))[0].positions[0].stats;
  EXPECT_EQ(stats.count, 4u);
  EXPECT_DOUBLE_EQ(stats.meanXPx, 511.75);
  EXPECT_NEAR(stats.stdXPx, std::sqrt(5.0 / 12.0), 1e-12);
}

TEST(SessionWriter, SummarizeKeepsPrecisionNearFiveHundredPixels) {
  std::vector<SampleRecord> samples(20);
  for (int i = 0; i < 20; ++i) samples[i].xPx = 511.5 + ((i % 2 == 0) ? 0.003 : -0.003);
  const SampleStats stats = summarize(samples);
  EXPECT_NEAR(stats.meanXPx, 511.5, 1e-12);
  EXPECT_NEAR(stats.stdXPx, 0.003 * std::sqrt(20.0 / 19.0), 1e-12);
  EXPECT_EQ(summarize({}).count, 0u);
}

TEST(SessionWriter, DuplicateCompletePositionIsAnErrorAndKeepsTheStoredOne) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, 5)));
  PositionBatch again = patternBatch(f.sequence, 5, 3);
  again.samples[0].xPx = 1.0;
  ASSERT_TRUE((*writer)->writePosition(again));  // accepted into the queue; fails on the thread
  auto flushed = (*writer)->flush();
  ASSERT_FALSE(flushed);
  EXPECT_EQ(flushed.error().code, Errc::InvalidArgument);
  EXPECT_NE(flushed.error().message.find("duplicate position ordinal"), std::string::npos)
      << flushed.error().message;
  EXPECT_NE(flushed.error().message.find("position 5"), std::string::npos);
  EXPECT_NE(flushed.error().message.find("bench.db"), std::string::npos);
  // Broken from now on: later calls report the same failure.
  EXPECT_FALSE((*writer)->writePosition(patternBatch(f.sequence, 6)));
  EXPECT_FALSE((*writer)->close());

  auto positions = (*f.store.sequences(f.session))[0].positions;
  ASSERT_EQ(positions.size(), 1u);
  auto samples = f.store.samples(positions[0].position.id);
  ASSERT_EQ(samples->size(), 20u);
  EXPECT_DOUBLE_EQ((*samples)[0].xPx, patternX(5, 0));
  EXPECT_EQ(*f.store.integrityCheck(), "ok");
}

TEST(SessionWriter, FailedPositionIsReplacedInPlaceOnRetry) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  PositionBatch failed = patternBatch(f.sequence, 2, 3);
  failed.position.status = PositionStatus::Failed;
  failed.events.push_back(
      EventRecord{1, Severity::Error, "lost_star", "sensor", "no star for 2 s", EventAction::Repeated});
  ASSERT_TRUE((*writer)->writePosition(failed));
  ASSERT_TRUE((*writer)->flush());
  EXPECT_TRUE(f.store.completedPositions(f.session)->empty());
  const PositionId firstId = (*f.store.sequences(f.session))[0].positions[0].position.id;

  PositionBatch retry = patternBatch(f.sequence, 2);
  retry.position.attempts = 2;
  ASSERT_TRUE((*writer)->writePosition(retry));
  ASSERT_TRUE((*writer)->flush());
  auto positions = (*f.store.sequences(f.session))[0].positions;
  ASSERT_EQ(positions.size(), 1u);
  EXPECT_EQ(positions[0].position.id, firstId);
  EXPECT_EQ(positions[0].position.record.status, PositionStatus::Complete);
  EXPECT_EQ(positions[0].position.record.attempts, 2);
  EXPECT_EQ(f.store.samples(firstId)->size(), 20u);
  auto events = f.store.events(f.session);
  ASSERT_EQ(events->size(), 1u);
  EXPECT_EQ((*events)[0].positionId, firstId);  // the failed attempt's fault stays linked
  const std::vector<PositionKey> expected = {{0, 2}};
  EXPECT_EQ(*f.store.completedPositions(f.session), expected);
}

TEST(SessionWriter, RefusesBadInputBeforeQueueing) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  PositionBatch nan = patternBatch(f.sequence, 0);
  nan.samples[4].xPx = std::nan("");
  auto refused = (*writer)->writePosition(nan);
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().code, Errc::InvalidArgument);
  EXPECT_NE(refused.error().message.find("sample 4"), std::string::npos) << refused.error().message;

  PositionBatch badWindow = patternBatch(f.sequence, 0);
  badWindow.windows.push_back(WindowRecord{1, 0, 0, 0, 3, 3, {1, 2, 3}});
  EXPECT_FALSE((*writer)->writePosition(badWindow));

  PositionBatch unordered = patternBatch(f.sequence, 0);
  unordered.samples[3].index = 1;
  EXPECT_FALSE((*writer)->writePosition(unordered));

  PositionBatch empty = patternBatch(f.sequence, 0, 0);
  EXPECT_FALSE((*writer)->writePosition(empty));

  PositionBatch infiniteAngle = patternBatch(f.sequence, 0);
  infiniteAngle.position.commandedOuterDeg = INFINITY;
  EXPECT_FALSE((*writer)->writePosition(infiniteAngle));

  SessionBatch badClock;
  badClock.clockEstimates.push_back(ClockEstimateRecord{0, std::nan(""), 0.0, 0, 0.0, false});
  EXPECT_FALSE((*writer)->writeSessionRecords(badClock));

  // Refused input does not break the writer.
  ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, 0)));
  ASSERT_TRUE((*writer)->close());
  EXPECT_EQ(f.store.summary(f.session)->samples, 20);
}

TEST(SessionWriter, UnknownSequenceIsReportedAtTheNextCall) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence + 100, 0)));
  auto flushed = (*writer)->flush();
  ASSERT_FALSE(flushed);
  EXPECT_EQ(flushed.error().code, Errc::NotFound);
  EXPECT_NE(flushed.error().message.find("no such sequence"), std::string::npos);
}

TEST(SessionWriter, RefusesASequenceOfAnotherSession) {
  Fixture f;
  auto other = f.store.createSession(exampleSession());
  auto otherSequence = f.store.addSequence({*other, 0, "x", "inner", "{}"});
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE((*writer)->writePosition(patternBatch(*otherSequence, 0)));
  auto flushed = (*writer)->flush();
  ASSERT_FALSE(flushed);
  EXPECT_NE(flushed.error().message.find("belongs to session"), std::string::npos);
  EXPECT_EQ(f.store.summary(*other)->positions, 0);
}

TEST(SessionWriter, OpenRefusesMissingSessionOrFile) {
  Fixture f;
  auto noSession = SessionWriter::open(f.path, 99);
  ASSERT_FALSE(noSession);
  EXPECT_EQ(noSession.error().code, Errc::NotFound);
  auto noFile = SessionWriter::open(f.dir.file("absent.db"), 1);
  ASSERT_FALSE(noFile);
  EXPECT_EQ(noFile.error().code, Errc::NotFound);
  EXPECT_FALSE(SessionWriter::open(f.path, f.session, WriterOptions{0}));
}

TEST(SessionWriter, ClosedWriterRefusesWrites) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE((*writer)->close());
  auto refused = (*writer)->writePosition(patternBatch(f.sequence, 0));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("closed"), std::string::npos);
}

TEST(SessionWriter, SmallQueueAppliesBackpressureWithoutLoss) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session, WriterOptions{2});
  for (int i = 0; i < 50; ++i) ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, i, 5)));
  ASSERT_TRUE((*writer)->close());
  EXPECT_LE((*writer)->stats().maxQueued, 2u);
  EXPECT_EQ(f.store.summary(f.session)->samples, 250);
  EXPECT_EQ(f.store.completedPositions(f.session)->size(), 50u);
}

TEST(SessionWriter, ReaderConnectionReadsConsistentSnapshotsWhileWriterWrites) {
  Fixture f;
  constexpr int kPositions = 150;
  constexpr int kHalf = kPositions / 2;
  auto writer = SessionWriter::open(f.path, f.session, WriterOptions{4});
  ASSERT_TRUE(writer);
  auto reader = Store::openReadOnly(f.path);
  ASSERT_TRUE(reader) << reader.error().describe();
  std::atomic<bool> halfway{false};
  std::atomic<bool> readerSawHalf{false};
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (int i = 0; i < kPositions; ++i) {
      if (!(*writer)->writePosition(patternBatch(f.sequence, i))) break;
      if (i == kHalf - 1) {
        // Hold the run half way until the reader has looked, so a mid-run read is certain.
        (void)(*writer)->flush();
        halfway = true;
        while (!readerSawHalf) std::this_thread::yield();
      }
    }
    (void)(*writer)->flush();
    done = true;
  });
  std::int64_t lastPositions = 0;
  int reads = 0;
  for (bool last = false; !last;) {
    last = done;
    const bool atHalf = halfway;  // read before the snapshot, so the snapshot is at least that late
    auto summary = reader->summary(f.session);
    if (!summary) {
      ADD_FAILURE() << summary.error().describe();
      readerSawHalf = true;
      break;
    }
    // Whole positions only: every position visible has all its 20 samples.
    EXPECT_EQ(summary->samples, 20 * summary->positions);
    EXPECT_GE(summary->positions, lastPositions);
    lastPositions = summary->positions;
    ++reads;
    if (atHalf && !readerSawHalf) {
      EXPECT_GE(summary->positions, kHalf);
      EXPECT_LT(summary->positions, kPositions);
      readerSawHalf = true;
    }
  }
  producer.join();
  EXPECT_EQ(lastPositions, kPositions);
  EXPECT_GT(reads, 1);
  ASSERT_TRUE((*writer)->close());
}

}  // namespace
}  // namespace sb::db
