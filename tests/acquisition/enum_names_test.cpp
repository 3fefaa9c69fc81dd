// The enum name tables (analysis/enum_names.h): the completeness check catches a table that misses,
// repeats or misnames an enumerator, and acquisition's tables read both ways. The stored names are
// the store's and the config files' format, so a few are pinned here as written.

#include "analysis/enum_names.h"

#include <gtest/gtest.h>

#include "acquisition/bench_config.h"
#include "acquisition/campaign_config.h"
#include "acquisition/fault_policy.h"
#include "acquisition/position_sampler.h"
#include "acquisition/procedure.h"

namespace sb::testing {
namespace {

enum class Colour { Red, Green, Blue };
enum class Small : unsigned char { A, B };

constexpr auto kColours =
    std::to_array<EnumName<Colour>>({{Colour::Blue, "blue"}, {Colour::Red, "red"}, {Colour::Green, "green"}});
constexpr auto kColoursMissingOne =
    std::to_array<EnumName<Colour>>({{Colour::Red, "red"}, {Colour::Green, "green"}});
constexpr auto kColoursRepeated = std::to_array<EnumName<Colour>>(
    {{Colour::Red, "red"}, {Colour::Green, "green"}, {Colour::Green, "blue"}});
constexpr auto kColoursSameName =
    std::to_array<EnumName<Colour>>({{Colour::Red, "red"}, {Colour::Green, "red"}, {Colour::Blue, "blue"}});
constexpr auto kColoursUnnamed =
    std::to_array<EnumName<Colour>>({{Colour::Red, "red"}, {Colour::Green, ""}, {Colour::Blue, "blue"}});
constexpr auto kSmall = std::to_array<EnumName<Small>>({{Small::A, "a"}, {Small::B, "b"}});

// Checked where a mistake would be made: at compile time.
static_assert(listsEveryEnumerator(kColours));
static_assert(!listsEveryEnumerator(kColoursMissingOne));
static_assert(!listsEveryEnumerator(kColoursRepeated));
static_assert(!listsEveryEnumerator(kColoursSameName));
static_assert(!listsEveryEnumerator(kColoursUnnamed));
static_assert(listsEveryEnumerator(kSmall));
static_assert(nameOf(kColours, Colour::Green) == "green");
static_assert(valueOf(kColours, "blue") == Colour::Blue);

TEST(EnumNames, ReadBothWaysAndFallBackForNoEnumerator) {
  EXPECT_EQ(nameOf(kColours, Colour::Red), "red");
  EXPECT_EQ(nameOf(kColours, static_cast<Colour>(7)), "?");
  EXPECT_EQ(nameOf(kColours, static_cast<Colour>(7), "none"), "none");
  EXPECT_EQ(valueOf(kColours, "green"), Colour::Green);
  EXPECT_EQ(valueOf(kColours, "Green"), std::nullopt);  // names are exact
  EXPECT_EQ(valueOf(kColours, ""), std::nullopt);
}

template <class E, std::size_t N>
void expectRoundTrip(const EnumNames<E, N>& names) {
  for (const EnumName<E>& n : names) {
    EXPECT_EQ(acq::toString(n.value), n.name);
    EXPECT_EQ(valueOf(names, acq::toString(n.value)), n.value) << n.name;
  }
}

TEST(EnumNames, AcquisitionsTablesReadBothWays) {
  expectRoundTrip(acq::kLinkKindNames);
  expectRoundTrip(acq::kSimTransportNames);
  expectRoundTrip(acq::kClockKindNames);
  expectRoundTrip(acq::kArchivePushNames);
  expectRoundTrip(acq::kFinalLampNames);
  expectRoundTrip(acq::kSettleModeNames);
  expectRoundTrip(acq::kApproachNames);
  expectRoundTrip(acq::kDeviceNames);
  expectRoundTrip(acq::kOperationNames);
  expectRoundTrip(acq::kFaultActionNames);
  expectRoundTrip(acq::kFaultKindNames);
  expectRoundTrip(acq::kRejectionNames);
  for (const auto& n : acq::kFaultKindNames) EXPECT_EQ(acq::faultKindFromString(n.name), n.value);
  for (const auto& n : acq::kRejectionNames) EXPECT_EQ(acq::rejectionFromString(n.name), n.value);
  EXPECT_EQ(acq::faultKindFromString("no_such_kind"), std::nullopt);
  EXPECT_EQ(acq::rejectionFromString("no_such_reason"), std::nullopt);
}

TEST(EnumNames, StoredNamesAsWritten) {
  EXPECT_EQ(acq::toString(acq::Device::StarSimulator), "star_simulator");
  EXPECT_EQ(acq::toString(acq::Operation::WaitStable), "wait_stable");
  EXPECT_EQ(acq::toString(acq::FaultAction::ClearAxisAndRepeat), "clear_axis_and_repeat");
  EXPECT_EQ(acq::toString(acq::FaultKind::AxisTargets), "axis_targets");
  EXPECT_EQ(acq::toString(acq::Rejection::SensorStatus), "sensor_status");
  EXPECT_EQ(acq::toString(acq::SimTransport::InProcess), "inprocess");
}

}  // namespace
}  // namespace sb::testing
