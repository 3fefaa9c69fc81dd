// Store::firstPositionStartNs (one query) against the SessionReader default (a walk over the
// sequences): the earliest start of a session's positions whatever their order, none for a session
// without positions, NotFound for a missing session.

#include <gtest/gtest.h>

#include "db/session_writer.h"
#include "db_test_support.h"

namespace sb::db {
namespace {

using testing::exampleSession;
using testing::patternBatch;
using testing::TempDir;

// The default implementation, as a reader without its own query answers.
Result<std::optional<std::int64_t>> byTheWalk(const Store& store, SessionId session) {
  return store.SessionReader::firstPositionStartNs(session);
}

TEST(FirstPositionStart, IsTheEarliestStartOfTheSessionsPositionsInAnyOrder) {
  TempDir dir;
  const auto path = dir.file("bench.db");
  auto store = Store::open(path);
  ASSERT_TRUE(store);
  const SessionId session = *store->createSession(exampleSession());
  const SessionId empty = *store->createSession(exampleSession());
  const SequenceId a = *store->addSequence({session, 0, "scurve_outer", "outer", "{}"});
  const SequenceId b = *store->addSequence({session, 1, "scurve_inner", "inner", "{}"});
  {
    auto writer = SessionWriter::open(path, session);
    // The first position of the first sequence started last (a position retried on resume).
    PositionBatch late = patternBatch(a, 0, 2);
    late.position.startedHostNs = 90'000'000'000;
    late.position.finishedHostNs = late.position.startedHostNs + 1;
    ASSERT_TRUE((*writer)->writePosition(late));
    ASSERT_TRUE((*writer)->writePosition(patternBatch(a, 3, 2)));  // starts at 3 s
    ASSERT_TRUE((*writer)->writePosition(patternBatch(b, 2, 2)));  // starts at 2 s
    ASSERT_TRUE((*writer)->close());
  }
  const auto first = store->firstPositionStartNs(session);
  ASSERT_TRUE(first) << first.error().describe();
  EXPECT_EQ(*first, std::optional<std::int64_t>(2'000'000'000));
  EXPECT_EQ(*byTheWalk(*store, session), *first);

  const auto none = store->firstPositionStartNs(empty);
  ASSERT_TRUE(none) << none.error().describe();
  EXPECT_FALSE(none->has_value());
  EXPECT_EQ(*byTheWalk(*store, empty), *none);

  const auto missing = store->firstPositionStartNs(99);
  ASSERT_FALSE(missing);
  EXPECT_EQ(missing.error().code, Errc::NotFound);
}

}  // namespace
}  // namespace sb::db
