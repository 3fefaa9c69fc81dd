// End-to-end: the bench file's [<instrument>.faults] tables reach the simulated instruments. A
// short campaign runs on the embedded simulated bench with a lossy sensor and a turntable that
// misses replies; the run must still store every position, and the store must show the faults.

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

// The embedded bench (every table optional) plus faults. retries = 0 so that a missed turntable
// reply reaches the runner's fault policy instead of being absorbed by the driver's resend.
constexpr const char* kFaultyBench = R"([bench]
name = "faulty"

[turntable]
kind = "sim"
retries = 0

[turntable.faults]
delay_units = [30]
drop_units = [45]

[sensor]
kind = "sim"

[sensor.faults]
star_lost_probability = 0.3
)";

struct StoredCounts {
  std::size_t positions = 0;
  std::size_t fullPositions = 0;
  std::size_t noStarEvents = 0;
  std::size_t turntableRetries = 0;
  std::string eventList;
};

StoredCounts storedCounts(const std::filesystem::path& db) {
  StoredCounts c;
  auto store = db::Store::openReadOnly(db);
  EXPECT_TRUE(store.has_value()) << (store ? "" : store.error().message);
  if (!store) return c;
  auto sequences = store->sequences(1);
  EXPECT_TRUE(sequences.has_value());
  if (sequences) {
    for (const auto& seq : *sequences) {
      for (const auto& p : seq.positions) {
        ++c.positions;
        if (p.stats.count == 5u) ++c.fullPositions;
      }
    }
  }
  auto events = store->events(1);
  EXPECT_TRUE(events.has_value());
  if (events) {
    for (const auto& e : *events) {
      c.eventList += e.event.device + " " + e.event.kind + " " + std::string(db::toString(e.event.action)) +
                     ": " + e.event.message + "\n";
      if (e.event.device == "sensor" && e.event.kind == "no_star") ++c.noStarEvents;
      if (e.event.device == "turntable" && e.event.action == db::EventAction::Retried) ++c.turntableRetries;
    }
  }
  return c;
}

TEST(FaultsWiringTest, BenchFileFaultsTakeEffectAndTheCampaignStillCompletes) {
  Workdir dir;
  dir.write("short.toml", shortCenterXCampaign(5));
  dir.write("faulty.toml", kFaultyBench);
  auto r = runProgram(dir, {"run", "short.toml", "--bench", "faulty.toml", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  EXPECT_EQ(r.lastOutLine(), "session 1");

  const StoredCounts c = storedCounts(dir.file("starbench.sqlite"));
  EXPECT_EQ(c.positions, 5u);
  EXPECT_EQ(c.fullPositions, 5u);
  // 30 % of ~25 exposures lost: the chance of none is 0.7^25 ~ 1e-4, and the seed is fixed.
  EXPECT_GE(c.noStarEvents, 1u) << c.eventList;
  EXPECT_GE(c.turntableRetries, 1u) << c.eventList;
}

TEST(FaultsWiringTest, AFollowingErrorFromTheBenchFileIsClearedAndThePositionRepeated) {
  // The positions run from about 2 s to 12 s of simulated time: 9 s falls inside.
  Workdir dir;
  dir.write("short.toml", shortCenterXCampaign(5));
  dir.write("axis.toml",
            "[bench]\nname = \"axis\"\n[turntable]\nkind = \"sim\"\n"
            "[turntable.faults]\nfollowing_error_at_ms = [9000]\n");
  auto r = runProgram(dir, {"run", "short.toml", "--bench", "axis.toml", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  const StoredCounts c = storedCounts(dir.file("starbench.sqlite"));
  EXPECT_EQ(c.fullPositions, 5u);
  EXPECT_NE(c.eventList.find("turntable axis_fault repeated"), std::string::npos) << c.eventList;
}

TEST(FaultsWiringTest, ALampFailureScheduledAfterTheCampaignDoesNotStopIt) {
  // It used to strike at power-up: the run paused at its first LAMP ON.
  Workdir dir;
  dir.write("short.toml", shortCenterXCampaign(5));
  dir.write("lamp.toml",
            "[bench]\nname = \"lamp\"\n[star_simulator]\nkind = \"sim\"\n[star_simulator.faults]\n"
            "lamp_failure_at_ms = [3600000]\nover_temperature_at_ms = [3600000]\n");
  auto r = runProgram(dir, {"run", "short.toml", "--bench", "lamp.toml", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  EXPECT_EQ(storedCounts(dir.file("starbench.sqlite")).fullPositions, 5u);
}

TEST(FaultsWiringTest, TheSameRunWithoutFaultsRecordsNoFaultEvents) {
  Workdir dir;
  dir.write("short.toml", shortCenterXCampaign(5));
  auto r = runProgram(dir, {"run", "short.toml", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  const StoredCounts c = storedCounts(dir.file("starbench.sqlite"));
  EXPECT_EQ(c.fullPositions, 5u);
  EXPECT_EQ(c.noStarEvents, 0u) << c.eventList;
  EXPECT_EQ(c.turntableRetries, 0u) << c.eventList;
}

TEST(FaultsWiringTest, LinkFaultsApplyToServedInstrumentsAndALostLinkIsAnEvent) {
  // The fast bench serves every instrument (TCP and a pty) on the steady clock; its turntable link
  // drops for 300 ms half a second after power-up, and the sensor's bytes are garbled now and then.
  Workdir dir;
  std::string campaign = shortCenterXCampaign(5);
  campaign = replaceOnce(campaign, "extra_settle_ms = 500", "extra_settle_ms = 50");
  dir.write("short.toml", campaign);
  std::string bench = readFile(sourceDir() / "configs" / "benches" / "fast.toml");
  bench +=
      "\n[turntable.faults]\nlink_drops = [[500, 300]]\n\n[sensor.faults]\ngarble_byte_probability = 0.001\n";
  dir.write("served.toml", bench);
  auto r = runProgram(dir, {"run", "short.toml", "--bench", "served.toml", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  const StoredCounts c = storedCounts(dir.file("starbench.sqlite"));
  EXPECT_EQ(c.fullPositions, 5u) << c.eventList;
  EXPECT_NE(c.eventList.find("turntable link_reconnected"), std::string::npos) << c.eventList;
}

TEST(FaultsWiringTest, ARecoveredReplyLossIsAnEventOfItsOwn) {
  // A dropped reply on an ASCII link is recovered by the driver (resync: discard, *IDN? again) and
  // the command goes through; the data cannot show it, so the session's events must.
  Workdir dir;
  dir.write("short.toml", shortCenterXCampaign(5));
  dir.write("lossy.toml",
            "[bench]\nname = \"lossy\"\n[turntable]\nkind = \"sim\"\n[turntable.faults]\n"
            "drop_probability = 0.05\n");
  auto r = runProgram(dir, {"run", "short.toml", "--bench", "lossy.toml", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err << r.out;
  const StoredCounts c = storedCounts(dir.file("starbench.sqlite"));
  EXPECT_EQ(c.fullPositions, 5u) << c.eventList;
  EXPECT_NE(c.eventList.find("turntable link_resync"), std::string::npos) << c.eventList;
}

TEST(FaultsWiringTest, LinkFaultsOnAHardwareLinkAreRefused) {
  Workdir dir;
  dir.write("short.toml", shortCenterXCampaign(5));
  dir.write("hw.toml",
            "[bench]\nname = \"hw\"\n[sensor]\nkind = \"tcp\"\n"
            "[sensor.faults]\ndrop_probability = 0.1\n");
  auto r = runProgram(dir, {"run", "short.toml", "--bench", "hw.toml", "--quiet"});
  EXPECT_EQ(r.exitCode, 2) << r.err << r.out;
}

}  // namespace
}  // namespace sb::testing
