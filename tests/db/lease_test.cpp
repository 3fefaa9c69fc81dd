// Who holds a lease: a PID alone does not name a process (PIDs are reused, a container's starbench
// may be PID 1 on every start), so the holder's start time decides.
#include "../../db/src/lease.h"

#include <gtest/gtest.h>
#include <unistd.h>

namespace sb::db {
namespace {

TEST(SessionLeaseHolder, ThisProcessIsItsPidHostAndStartTime) {
  const SessionLease mine = lease::thisProcess("2026-12-16T00:00:00Z");
  EXPECT_TRUE(lease::isThisProcess(mine));
  EXPECT_FALSE(lease::holderGone(mine));
}

TEST(SessionLeaseHolder, TheSamePidStartedAtAnotherTimeIsAnotherProcessAndGone) {
  SessionLease earlier = lease::thisProcess("2026-12-16T00:00:00Z");
  ASSERT_FALSE(earlier.processStart.empty());
  earlier.processStart = "1";  // the clock tick a killed run with this PID started at
  EXPECT_FALSE(lease::isThisProcess(earlier));
  EXPECT_TRUE(lease::holderGone(earlier));
}

TEST(SessionLeaseHolder, ALeaseOfAnotherHostIsNeverJudgedGone) {
  SessionLease remote = lease::thisProcess("2026-12-16T00:00:00Z");
  remote.host += "-elsewhere";
  remote.processStart = std::string("1");  // not `= "1"`: GCC 12 at -O3 warns a false -Wrestrict
  EXPECT_FALSE(lease::isThisProcess(remote));
  EXPECT_FALSE(lease::holderGone(remote));
}

}  // namespace
}  // namespace sb::db
