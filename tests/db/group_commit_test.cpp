// Group commit of the SessionWriter: batches found queued together are committed in one
// transaction, each stored whole and exactly once; a failing batch in a group is the only one
// rolled back with what follows it, the ones before it stay committed.
//
// To make the writer thread find a queue, another connection holds the store's write lock (as a
// second writer would): the thread waits at BEGIN (the busy timeout, 5 s) with the first batch(es)
// while the test queues the rest, and takes them as groups once the lock is given back.

#include <gtest/gtest.h>
#include <sqlite3.h>

#include <functional>
#include <map>
#include <stdexcept>

#include "db/session_writer.h"
#include "db/store.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::patternBatch;
using testing::patternX;

class WriteLock {
 public:
  explicit WriteLock(const std::filesystem::path& path) {
    if (sqlite3_open(path.c_str(), &db_) != SQLITE_OK ||
        sqlite3_exec(db_, "BEGIN IMMEDIATE", nullptr, nullptr, nullptr) != SQLITE_OK) {
      sqlite3_close(db_);
      throw std::runtime_error("cannot take the write lock of " + path.string());
    }
  }
  ~WriteLock() { release(); }
  WriteLock(const WriteLock&) = delete;
  WriteLock& operator=(const WriteLock&) = delete;
  void release() {
    if (db_ == nullptr) return;
    (void)sqlite3_exec(db_, "COMMIT", nullptr, nullptr, nullptr);
    sqlite3_close(db_);
    db_ = nullptr;
  }

 private:
  sqlite3* db_ = nullptr;
};

struct Fixture : testing::SessionStoreFixture {
  // Ordinal -> its sample count, for every position stored; fails the test on a duplicate.
  std::map<std::int64_t, std::size_t> storedPositions() {
    std::map<std::int64_t, std::size_t> stored;
    auto sequences = store.sequences(session);
    EXPECT_TRUE(sequences);
    if (!sequences) return stored;
    for (const SequenceSummary& s : *sequences) {
      for (const PositionSummary& p : s.positions) {
        EXPECT_TRUE(stored.emplace(p.position.record.ordinal, p.stats.count).second)
            << "position " << p.position.record.ordinal << " stored twice";
      }
    }
    return stored;
  }
};

WriterOptions groupsOf(std::size_t batches, std::size_t rows = 4096) {
  WriterOptions options;
  options.maxGroupBatches = batches;
  options.maxGroupRows = rows;
  return options;
}

TEST(GroupCommit, ManyQueuedBatchesAreStoredEachOnceInFewTransactions) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session, groupsOf(16));
  ASSERT_TRUE(writer) << writer.error().describe();
  WriteLock lock(f.path);
  for (int i = 0; i < 40; ++i) {
    ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, i)));
    if (i == 20) {
      SessionBatch loose;
      loose.events.push_back(EventRecord{5, Severity::Info, "note", "runner", "half way", EventAction::None});
      ASSERT_TRUE((*writer)->writeSessionRecords(loose));
    }
  }
  lock.release();
  ASSERT_TRUE((*writer)->flush());
  const WriterStats stats = (*writer)->stats();
  EXPECT_EQ(stats.positionsCommitted, 40);
  EXPECT_EQ(stats.samplesCommitted, 800);
  // 41 batches: the first group (what the thread took before it met the lock), then groups of 16.
  EXPECT_GE(stats.transactionsCommitted, 3);
  EXPECT_LE(stats.transactionsCommitted, 4);
  ASSERT_TRUE((*writer)->close());

  const auto stored = f.storedPositions();
  ASSERT_EQ(stored.size(), 40u);
  for (const auto& [ordinal, samples] : stored) {
    EXPECT_EQ(samples, 20u) << "position " << ordinal;
  }
  EXPECT_EQ(stored.begin()->first, 0);
  EXPECT_EQ(stored.rbegin()->first, 39);
  auto summary = f.store.summary(f.session);
  EXPECT_EQ(summary->samples, 800);
  EXPECT_EQ(summary->events, 1);
  const auto last = (*f.store.sequences(f.session))[0].positions.back();
  EXPECT_DOUBLE_EQ((*f.store.samples(last.position.id))[7].xPx, patternX(last.position.record.ordinal, 7));
  EXPECT_EQ(*f.store.integrityCheck(), "ok");
}

TEST(GroupCommit, AGroupStaysWithinItsRowsAndABiggerBatchIsCommittedAlone) {
  Fixture f;
  // 21 rows a position (its row and 20 samples): 2 fit into 50 rows, none with another into 30.
  auto pairs = SessionWriter::open(f.path, f.session, groupsOf(64, 50));
  ASSERT_TRUE(pairs);
  {
    WriteLock lock(f.path);
    for (int i = 0; i < 10; ++i) ASSERT_TRUE((*pairs)->writePosition(patternBatch(f.sequence, i)));
  }
  ASSERT_TRUE((*pairs)->close());
  EXPECT_EQ((*pairs)->stats().positionsCommitted, 10);
  EXPECT_GE((*pairs)->stats().transactionsCommitted, 5);
  EXPECT_LE((*pairs)->stats().transactionsCommitted, 6);

  auto alone = SessionWriter::open(f.path, f.session, groupsOf(64, 30));
  ASSERT_TRUE(alone);
  {
    WriteLock lock(f.path);
    for (int i = 10; i < 20; ++i) ASSERT_TRUE((*alone)->writePosition(patternBatch(f.sequence, i)));
  }
  ASSERT_TRUE((*alone)->close());
  EXPECT_EQ((*alone)->stats().positionsCommitted, 10);
  EXPECT_EQ((*alone)->stats().transactionsCommitted, 10);
  EXPECT_EQ(f.storedPositions().size(), 20u);
}

TEST(GroupCommit, ALoneBatchIsCommittedAtOnceInItsOwnTransaction) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session);
  ASSERT_TRUE(writer);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, i)));
    ASSERT_TRUE((*writer)->flush());  // a real-time bench: each position alone in the queue
    EXPECT_EQ(f.storedPositions().size(), static_cast<std::size_t>(i + 1));
  }
  EXPECT_EQ((*writer)->stats().transactionsCommitted, 5);
}

// A bad batch among queued ones: the ones before it are committed (also those of its own group),
// it and everything after it are not, and the error names it and counts what was dropped.
void expectBadBatchStopsTheGroupThere(const std::function<PositionBatch(SequenceId)>& bad,
                                      std::string_view reason, std::string_view named) {
  Fixture f;
  auto writer = SessionWriter::open(f.path, f.session, groupsOf(64));
  ASSERT_TRUE(writer);
  {
    WriteLock lock(f.path);
    for (int i = 0; i < 10; ++i) ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, i)));
    ASSERT_TRUE((*writer)->writePosition(bad(f.sequence)));
    for (int i = 10; i < 19; ++i) ASSERT_TRUE((*writer)->writePosition(patternBatch(f.sequence, i)));
  }
  auto flushed = (*writer)->flush();
  ASSERT_FALSE(flushed);
  const std::string& message = flushed.error().message;
  EXPECT_NE(message.find(reason), std::string::npos) << message;
  EXPECT_NE(message.find(named), std::string::npos) << message;
  EXPECT_NE(message.find("bench.db"), std::string::npos) << message;
  EXPECT_NE(message.find("(9 batches queued after it were not written)"), std::string::npos) << message;
  const WriterStats stats = (*writer)->stats();
  EXPECT_EQ(stats.positionsCommitted, 10);
  EXPECT_EQ(stats.samplesCommitted, 200);
  // Broken from now on.
  auto later = (*writer)->writePosition(patternBatch(f.sequence, 30));
  ASSERT_FALSE(later);
  EXPECT_EQ(later.error().message, message);
  EXPECT_FALSE((*writer)->close());

  const auto stored = f.storedPositions();
  ASSERT_EQ(stored.size(), 10u);
  EXPECT_EQ(stored.begin()->first, 0);
  EXPECT_EQ(stored.rbegin()->first, 9);
  for (const auto& [ordinal, samples] : stored) EXPECT_EQ(samples, 20u) << "position " << ordinal;
  EXPECT_EQ(f.store.summary(f.session)->samples, 200);
  EXPECT_EQ(*f.store.integrityCheck(), "ok");
}

TEST(GroupCommit, AnUnknownSequenceInAGroupKeepsTheBatchesBeforeIt) {
  expectBadBatchStopsTheGroupThere([](SequenceId) { return patternBatch(77, 50); }, "no such sequence",
                                   "sequence id 77 position 50");
}

TEST(GroupCommit, ADuplicateOfABatchOfTheSameGroupKeepsTheBatchesBeforeIt) {
  // Position 3 is queued (and written) earlier, in the same transaction or an earlier one.
  const auto again = [](SequenceId sequence) {
    PositionBatch batch = patternBatch(sequence, 3, 5);
    batch.samples[0].xPx = 1.0;
    return batch;
  };
  expectBadBatchStopsTheGroupThere(again, "duplicate position ordinal", "position 3");
}

TEST(GroupCommit, RefusesGroupBoundsOfZero) {
  Fixture f;
  EXPECT_FALSE(SessionWriter::open(f.path, f.session, groupsOf(0)));
  auto noRows = SessionWriter::open(f.path, f.session, groupsOf(8, 0));
  ASSERT_FALSE(noRows);
  EXPECT_EQ(noRows.error().code, Errc::InvalidArgument);
}

}  // namespace
}  // namespace sb::db
