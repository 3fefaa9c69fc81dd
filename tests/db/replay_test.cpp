#include "db/replay.h"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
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

// A session of three sequences with a failed position in the middle of the first.
struct StoredSession {
  SessionId session = 0;
  std::vector<SequenceId> sequences;
};

StoredSession storeThreeSequences(const std::filesystem::path& path) {
  auto store = Store::open(path);
  StoredSession stored;
  stored.session = *store->createSession(exampleSession());
  for (int s = 0; s < 3; ++s) {
    stored.sequences.push_back(*store->addSequence(
        {stored.session, s, "seq-" + std::to_string(s), s == 2 ? "both" : "outer", "{}"}));
  }
  auto writer = SessionWriter::open(path, stored.session);
  for (int s = 0; s < 3; ++s) {
    for (int k = 0; k < 4 + s; ++k) {
      PositionBatch batch = patternBatch(stored.sequences[static_cast<std::size_t>(s)], k, 3 + k);
      batch.position.startedHostNs = 1'000'000'000LL * (10 * s + k) + 17;
      if (s == 0 && k == 2) batch.position.status = PositionStatus::Failed;
      EXPECT_TRUE((*writer)->writePosition(batch));
    }
  }
  EXPECT_TRUE((*writer)->close());
  return stored;
}

TEST(ReplayStream, OneSequenceAtATimeWithFailedPositionsFlaggedAndTheirStartTimes) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  const StoredSession stored = storeThreeSequences(path);
  auto store = Store::openReadOnly(path);
  std::vector<ReplaySequence> seen;
  auto status = forEachReplaySequence(*store, stored.session, [&](ReplaySequence&& sequence) -> Status {
    seen.push_back(std::move(sequence));
    return {};
  });
  ASSERT_TRUE(status) << status.error().describe();
  ASSERT_EQ(seen.size(), 3u);
  for (std::size_t s = 0; s < 3; ++s) {
    const ReplaySequence& sequence = seen[s];
    EXPECT_EQ(sequence.ordinal, static_cast<std::int64_t>(s));
    EXPECT_EQ(sequence.sequenceId, stored.sequences[s]);
    EXPECT_EQ(sequence.procedureName, "seq-" + std::to_string(s));
    ASSERT_EQ(sequence.points.size(), 4 + s);
    for (std::size_t k = 0; k < sequence.points.size(); ++k) {
      const ReplayPoint& point = sequence.points[k];
      const auto ordinal = static_cast<std::int64_t>(k);
      EXPECT_EQ(point.positionOrdinal, ordinal);
      EXPECT_EQ(point.startedHostNs, 1'000'000'000LL * static_cast<std::int64_t>(10 * s + k) + 17);
      const bool failed = s == 0 && k == 2;
      EXPECT_EQ(point.complete, !failed);
      // A failed position's stats are empty although it stored samples.
      EXPECT_EQ(point.stats.count, failed ? 0u : 3 + k);
      if (!failed) {
        EXPECT_DOUBLE_EQ(point.stats.meanXPx,
                         summarize(patternBatch(0, ordinal, static_cast<int>(3 + k)).samples).meanXPx);
      }
    }
  }
}

TEST(ReplayStream, ReplayIsTheStreamWithoutTheFailedPositions) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  const StoredSession stored = storeThreeSequences(path);
  auto store = Store::open(path);
  auto whole = replay(*store, stored.session);
  ASSERT_TRUE(whole) << whole.error().describe();
  ASSERT_EQ(whole->size(), 3u);
  EXPECT_EQ((*whole)[0].points.size(), 3u);  // 4 stored, one failed
  std::size_t s = 0;
  auto status = forEachReplaySequence(*store, stored.session, [&](ReplaySequence&& sequence) -> Status {
    const ReplaySequence& collected = (*whole)[s++];
    EXPECT_EQ(collected.sequenceId, sequence.sequenceId);
    EXPECT_EQ(collected.scannedAxis, sequence.scannedAxis);
    std::size_t k = 0;
    for (const ReplayPoint& point : sequence.points) {
      if (!point.complete) continue;
      const ReplayPoint& other = collected.points[k++];
      EXPECT_EQ(other.positionOrdinal, point.positionOrdinal);
      EXPECT_EQ(other.startedHostNs, point.startedHostNs);
      EXPECT_EQ(other.stats.meanXPx, point.stats.meanXPx);  // bit for bit
      EXPECT_EQ(other.stats.stdYPx, point.stats.stdYPx);
    }
    EXPECT_EQ(k, collected.points.size());
    return {};
  });
  ASSERT_TRUE(status);
  EXPECT_EQ(s, 3u);
  // Store::sequences() reads the same statistics through the same walk.
  auto sequences = store->sequences(stored.session);
  ASSERT_TRUE(sequences);
  ASSERT_EQ(sequences->size(), 3u);
  EXPECT_EQ((*sequences)[1].positions[4].stats.meanXPx, (*whole)[1].points[4].stats.meanXPx);
}

TEST(ReplayStream, AnErrorFromTheCallbackStopsTheWalkAndIsReturned) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  const StoredSession stored = storeThreeSequences(path);
  auto store = Store::open(path);
  int calls = 0;
  auto status = forEachReplaySequence(*store, stored.session, [&](ReplaySequence&&) -> Status {
    ++calls;
    return fail(Errc::NotUsable, "enough");
  });
  ASSERT_FALSE(status);
  EXPECT_EQ(status.error().message, "enough");
  EXPECT_EQ(calls, 1);
  // The read transaction ended with the walk: the store writes again.
  EXPECT_TRUE(store->setSessionStatus(stored.session, SessionStatus::Completed, ""));
  auto missing = forEachReplaySequence(*store, 42, [](ReplaySequence&&) -> Status { return {}; });
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::NotFound);
}

// A file the store_show fuzz target made (tests/db/data/damaged-samples-index.sqlite): its samples
// index lists a position the positions table does not, which once threw std::out_of_range out of
// Store::sequences. Now one Storage error naming the sequence and the damage; the file is left as
// it was (opened read-only).
TEST(Replay, ADamagedIndexIsAnErrorNamingTheSequenceNotAThrow) {
  const char* sourceDir = std::getenv("STARBENCH_SOURCE_DIR");
  const std::filesystem::path here = sourceDir && *sourceDir
                                         ? std::filesystem::path(sourceDir) / "tests" / "db"
                                         : std::filesystem::path(__FILE__).parent_path();
  TempDir dir;
  const auto copy = dir.path() / "damaged.sqlite";
  std::filesystem::copy_file(here / "data" / "damaged-samples-index.sqlite", copy);
  auto store = Store::openReadOnly(copy);
  ASSERT_TRUE(store.has_value()) << store.error().message;
  auto replayed = replay(*store, 1);
  ASSERT_FALSE(replayed.has_value());
  EXPECT_EQ(replayed.error().code, Errc::Storage);
  EXPECT_NE(replayed.error().message.find("sequence 0 of session 1"), std::string::npos)
      << replayed.error().message;
  EXPECT_NE(replayed.error().message.find("damaged"), std::string::npos) << replayed.error().message;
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
