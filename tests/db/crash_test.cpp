// A kill -9 at any moment loses at most the positions in flight: a child process writes
// positions in a loop through SessionWriter and is SIGKILLed at a seeded-random moment, several
// times over the same file; each round resumes from completedPositions(). The child writes faster
// than one commit a position, so its writer thread finds the queue full nearly always and commits
// groups of up to 8 positions: the kill lands inside group transactions and between them.

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <random>
#include <set>
#include <thread>

#include "db/session_writer.h"
#include "db/store.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::patternBatch;
using testing::patternX;
using testing::patternY;
using testing::TempDir;

constexpr int kSamplesPerPosition = 20;

// The child: never returns into the test framework.
[[noreturn]] void writeUntilKilled(const std::filesystem::path& path, SessionId session, SequenceId sequence,
                                   int readyFd) {
  auto store = Store::open(path, OpenMode::OpenExisting);
  if (!store) _exit(2);
  // One writer per session: the previous round's child was killed holding the lease.
  if (!store->claimSession(session)) _exit(7);
  auto done = store->completedPositions(session);
  if (!done) _exit(3);
  const auto next = static_cast<std::int64_t>(done->size());  // complete positions form a prefix
  WriterOptions options;
  options.queueCapacity = 8;
  options.maxGroupBatches = 8;
  auto writer = SessionWriter::open(path, session, options);
  if (!writer) _exit(4);
  const char ready = 'r';
  if (write(readyFd, &ready, 1) != 1) _exit(5);
  for (std::int64_t ordinal = next; ordinal < next + 1'000'000; ++ordinal) {
    if (!(*writer)->writePosition(patternBatch(sequence, ordinal, kSamplesPerPosition))) _exit(6);
  }
  _exit(0);
}

TEST(StoreCrash, SigkillAtRandomMomentsLosesAtMostThePositionsInFlight) {
  TempDir dir;
  const auto path = dir.file("crash.db");
  SessionId session = 0;
  SequenceId sequence = 0;
  {
    auto store = Store::open(path);
    ASSERT_TRUE(store);
    session = *store->createSession(exampleSession());
    sequence = *store->addSequence({session, 0, "scurve_outer", "outer", "{}"});
    ASSERT_TRUE(store->releaseSession(session));  // the children write it
  }
  std::mt19937 random(20261213);
  std::uniform_int_distribution<int> delayMs(1, 60);
  std::int64_t previous = 0;
  constexpr int kRounds = 6;
  for (int round = 0; round < kRounds; ++round) {
    int pipeFds[2];
    ASSERT_EQ(pipe(pipeFds), 0);
    const pid_t child = fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      close(pipeFds[0]);
      writeUntilKilled(path, session, sequence, pipeFds[1]);
    }
    close(pipeFds[1]);
    char ready = 0;
    ASSERT_EQ(read(pipeFds[0], &ready, 1), 1) << "child failed before writing (round " << round << ")";
    close(pipeFds[0]);
    std::this_thread::sleep_for(std::chrono::milliseconds(delayMs(random)));
    {
      // A reader in this process while the child writes: only whole positions are visible.
      auto reader = Store::openReadOnly(path);
      ASSERT_TRUE(reader) << reader.error().describe();
      auto summary = reader->summary(session);
      ASSERT_TRUE(summary) << summary.error().describe();
      EXPECT_EQ(summary->samples, kSamplesPerPosition * summary->positions);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(delayMs(random)));
    ASSERT_EQ(kill(child, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exited by itself with " << WEXITSTATUS(status);

    auto store = Store::open(path, OpenMode::OpenExisting);
    ASSERT_TRUE(store) << store.error().describe();
    ASSERT_EQ(*store->integrityCheck(), "ok") << "round " << round;
    auto sequences = store->sequences(session);
    ASSERT_TRUE(sequences);
    ASSERT_EQ(sequences->size(), 1u);
    const auto& positions = (*sequences)[0].positions;
    // The positions present are exactly 0 .. n-1 (no gap, no duplicate), each with all its samples.
    std::set<std::int64_t> ordinals;
    for (const PositionSummary& p : positions) {
      EXPECT_TRUE(ordinals.insert(p.position.record.ordinal).second)
          << "duplicate " << p.position.record.ordinal;
      EXPECT_EQ(p.position.record.status, PositionStatus::Complete);
      ASSERT_EQ(p.stats.count, static_cast<std::size_t>(kSamplesPerPosition))
          << "position " << p.position.record.ordinal;
    }
    const auto count = static_cast<std::int64_t>(positions.size());
    if (!ordinals.empty()) {
      EXPECT_EQ(*ordinals.begin(), 0);
      EXPECT_EQ(*ordinals.rbegin(), count - 1);
    }
    EXPECT_GE(count, previous) << "committed positions were lost in round " << round;
    previous = count;
    // Spot-check stored values against the pattern on the last position.
    if (!positions.empty()) {
      auto samples = store->samples(positions.back().position.id);
      ASSERT_TRUE(samples);
      const std::int64_t ordinal = positions.back().position.record.ordinal;
      for (const SampleRecord& s : *samples) {
        EXPECT_DOUBLE_EQ(s.xPx, patternX(ordinal, s.index));
        EXPECT_DOUBLE_EQ(s.yPx, patternY(ordinal, s.index));
      }
    }
  }
  EXPECT_GT(previous, 0) << "no round got to commit a position";
  RecordProperty("positions_committed", static_cast<int>(previous));
}

}  // namespace
}  // namespace sb::db
