// The driver registry: names to factories, the standard set, and no name registered twice.

#include "devices/driver_registry.h"

#include <gtest/gtest.h>

#include <stdexcept>

#include "devices/skeleton_turntable_driver.h"

namespace sb::devices {
namespace {

TEST(DriverRegistry, StandardDriversKnowTheIcdDialectAndTheSkeleton) {
  const DriverRegistry drivers = standardDrivers();
  EXPECT_NE(drivers.turntable(kIcdAsciiDriver), nullptr);
  EXPECT_NE(drivers.starSimulator(kIcdAsciiDriver), nullptr);
  EXPECT_EQ(drivers.turntable("no-such-dialect"), nullptr);
  EXPECT_EQ(drivers.starSimulator(kSkeletonTurntableDriver), nullptr);  // a turntable driver only
  EXPECT_EQ(drivers.turntableNames(), (std::vector<std::string>{"icd-ascii", "skeleton"}));
  EXPECT_EQ(drivers.starSimulatorNames(), (std::vector<std::string>{"icd-ascii"}));
  EXPECT_EQ(quotedList(drivers.turntableNames()), "\"icd-ascii\", \"skeleton\"");
}

TEST(DriverRegistry, ANameRegisteredTwiceIsRefused) {
  DriverRegistry drivers;
  drivers.addTurntable("mine", makeSkeletonTurntable);
  EXPECT_THROW(drivers.addTurntable("mine", makeSkeletonTurntable), std::invalid_argument);
  EXPECT_THROW(drivers.addTurntable("", makeSkeletonTurntable), std::invalid_argument);
}

}  // namespace
}  // namespace sb::devices
