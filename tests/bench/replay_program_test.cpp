// End-to-end tests of `starbench replay` and of a bench file with kind = "replay": a small
// campaign on the embedded simulated bench, replayed as fast as it goes, must analyse to the same
// numbers to the last digit; bad input gets one clear message.

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <string>

#include "bench/program_test_support.h"
#include "db/store.h"

namespace sb::testing {
namespace {

// Small but with what makes a replay hard: approach legs, a reference revisit (the drift
// correction reads the positions' times), random positions far apart.
constexpr const char* kCampaign = R"toml(
[campaign]
name = "small-replay"
operator = "test"
notes = "replay test"

[star]
magnitude = 4.0
band_nm = [560, 820]

[sampling]
samples = 5

[reference]
outer_deg = 0.0
inner_deg = 0.0
every_positions = 32
samples = 5

[[procedure]]
type = "random_positions"
name = "random-error"
count = 4
seed = 7
outer_min_deg = -6.0
outer_max_deg = 6.0
inner_min_deg = -6.0
inner_max_deg = 6.0

[[procedure]]
type = "scurve"
name = "center-x"
axis = "outer"
start_deg = 0.0
step_deg = 0.0004
count = 64
approach = "positive"
overshoot_deg = 0.01
)toml";

nlohmann::json analysis(const Workdir& dir, const std::string& db, int session) {
  auto r = runProgram(dir, {"analyse", std::to_string(session), "--db", db, "--json"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  auto j = nlohmann::json::parse(r.out);
  j.erase("session");
  return j;
}

class ReplayProgram : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_.write("campaign.toml", kCampaign);
    auto r = runProgram(dir_, {"run", "campaign.toml", "--db", "a.sqlite", "--quiet"});
    ASSERT_EQ(r.exitCode, 0) << r.err;
    ASSERT_EQ(r.lastOutLine(), "session 1");
  }
  Workdir dir_;
};

TEST_F(ReplayProgram, MaxSpeedReplayAnalysesToTheSameNumbers) {
  auto r = runProgram(dir_, {"replay", "1", "--db", "a.sqlite", "--max-speed", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.lastOutLine(), "session 2");
  EXPECT_EQ(analysis(dir_, "a.sqlite", 1).dump(), analysis(dir_, "a.sqlite", 2).dump());

  auto store = db::Store::openReadOnly(dir_.file("a.sqlite"));
  ASSERT_TRUE(store) << store.error().message;
  auto replayed = store->session(2);
  ASSERT_TRUE(replayed);
  EXPECT_EQ(replayed->status, db::SessionStatus::Completed);
  auto original = store->session(1);
  ASSERT_TRUE(original);
  // The source by its id, its UUID (what the archive knows it by) and its file.
  ASSERT_FALSE(original->uuid.empty());
  EXPECT_EQ(replayed->info.notes.rfind("replay of session 1 (UUID " + original->uuid + ") of ", 0), 0u)
      << replayed->info.notes;
  EXPECT_NE(replayed->info.notes.find(dir_.file("a.sqlite").string()), std::string::npos)
      << replayed->info.notes;
  EXPECT_NE(replayed->uuid, original->uuid) << "the replay is a session of its own";
  EXPECT_EQ(replayed->info.campaignText, original->info.campaignText);
  EXPECT_EQ(replayed->info.turntableIdn, original->info.turntableIdn);
  // Sample for sample: the same centroids, frame counters and sensor times at every position.
  auto a = store->sequences(1);
  auto b = store->sequences(2);
  ASSERT_TRUE(a && b);
  ASSERT_EQ(a->size(), b->size());
  for (std::size_t s = 0; s < a->size(); ++s) {
    ASSERT_EQ((*a)[s].positions.size(), (*b)[s].positions.size());
    for (std::size_t p = 0; p < (*a)[s].positions.size(); ++p) {
      const auto& pa = (*a)[s].positions[p].position;
      const auto& pb = (*b)[s].positions[p].position;
      EXPECT_EQ(pb.record.settleTimeNs, pa.record.settleTimeNs);
      EXPECT_EQ(pb.record.readbackOuterDeg, pa.record.readbackOuterDeg);
      auto sa = store->samples(pa.id);
      auto sb = store->samples(pb.id);
      ASSERT_TRUE(sa && sb);
      ASSERT_EQ(sa->size(), sb->size());
      for (std::size_t i = 0; i < sa->size(); ++i) {
        EXPECT_EQ((*sb)[i].frameCounter, (*sa)[i].frameCounter);
        EXPECT_EQ((*sb)[i].sensorTimeUs, (*sa)[i].sensorTimeUs);
        EXPECT_EQ((*sb)[i].xPx, (*sa)[i].xPx);
        EXPECT_EQ((*sb)[i].yPx, (*sa)[i].yPx);
      }
    }
  }
}

TEST_F(ReplayProgram, ReplaysIntoAnotherStoreAtAHighSpeed) {
  auto r = runProgram(
      dir_, {"replay", "1", "--db", "a.sqlite", "--into", "b.sqlite", "--speed", "1000000", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  EXPECT_EQ(r.lastOutLine(), "session 1");
  EXPECT_EQ(analysis(dir_, "a.sqlite", 1).dump(), analysis(dir_, "b.sqlite", 1).dump());
}

TEST_F(ReplayProgram, ABenchFileOfKindReplayRunsTheCampaignOnTheRecord) {
  const std::string replay = "kind = \"replay\"\nstore = \"a.sqlite\"\nsession = 1\n";
  dir_.write("replay.toml", "[turntable]\n" + replay + "[star_simulator]\n" + replay + "[sensor]\n" + replay);
  auto r =
      runProgram(dir_, {"run", "campaign.toml", "--bench", "replay.toml", "--db", "c.sqlite", "--quiet"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  auto store = db::Store::openReadOnly(dir_.file("c.sqlite"));
  ASSERT_TRUE(store);
  auto summary = store->summary(1);
  ASSERT_TRUE(summary);
  EXPECT_EQ(summary->session.status, db::SessionStatus::Completed);
  auto original = db::Store::openReadOnly(dir_.file("a.sqlite"));
  ASSERT_TRUE(original);
  EXPECT_EQ(summary->positionsComplete, original->summary(1)->positionsComplete);
  // The data are the recorded session's, and so is the analysis: its optics truth from that
  // session's stored bench (a replay bench has no optics), to the last digit.
  EXPECT_EQ(analysis(dir_, "c.sqlite", 1).dump(), analysis(dir_, "a.sqlite", 1).dump());
  r = runProgram(dir_, {"analyse", "1", "--db", "c.sqlite"});
  EXPECT_EQ(r.exitCode, 0) << r.err;
  EXPECT_NE(
      r.err.find("measured on a replay of session 1 (UUID " + original->session(1)->uuid + ") in a.sqlite"),
      std::string::npos)
      << r.err;

  // A campaign the session did not record: the first move elsewhere is refused, naming it.
  std::string other = kCampaign;
  other.replace(other.find("step_deg = 0.0004"), 17, "step_deg = 0.0008");
  dir_.write("other.toml", other);
  r = runProgram(dir_, {"run", "other.toml", "--bench", "replay.toml", "--db", "c.sqlite", "--quiet"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("no recorded position at outer 0.00080, inner 0.00000 deg"), std::string::npos)
      << r.err;
}

// `monitor` on a replay bench shows the recorded star lists: the sensor answers from the record
// (at its first recorded position, where a replayed sensor is before any move) as a live one would.
TEST_F(ReplayProgram, MonitorShowsTheRecordedStarListsOfAReplayBench) {
  const std::string replay = "kind = \"replay\"\nstore = \"a.sqlite\"\nsession = 1\n";
  dir_.write("replay.toml", "[turntable]\n" + replay + "[star_simulator]\n" + replay + "[sensor]\n" + replay);
  auto r = runProgram(dir_, {"monitor", "--frames", "3", "--bench", "replay.toml"});
  ASSERT_EQ(r.exitCode, 0) << r.err;
  ASSERT_EQ(r.outLines().size(), 3u) << r.out;
  EXPECT_NE(r.out.find("stars 1"), std::string::npos) << r.out;
  // The centroid shown is the one recorded at that position.
  auto store = db::Store::openReadOnly(dir_.file("a.sqlite"));
  ASSERT_TRUE(store);
  auto sequences = store->sequences(1);
  ASSERT_TRUE(sequences);
  ASSERT_FALSE(sequences->empty());
  ASSERT_FALSE(sequences->front().positions.empty());
  auto samples = store->samples(sequences->front().positions.front().position.id);
  ASSERT_TRUE(samples);
  ASSERT_FALSE(samples->empty());
  EXPECT_NE(r.out.find(fmt::format("x {:9.4f}", samples->front().xPx)), std::string::npos)
      << r.out << " (first recorded sample x " << samples->front().xPx << ")";
}

TEST_F(ReplayProgram, AMixedReplayBenchIsRefusedNamingTheKey) {
  dir_.write("mixed.toml", "[sensor]\nkind = \"replay\"\nstore = \"a.sqlite\"\nsession = 1\n");
  auto r =
      runProgram(dir_, {"run", "campaign.toml", "--bench", "mixed.toml", "--db", "c.sqlite", "--dry-run"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("turntable.kind = \"sim\": a replayed bench replays every instrument"),
            std::string::npos)
      << r.err;
}

TEST_F(ReplayProgram, NoSuchSessionIsOneClearMessage) {
  auto r = runProgram(dir_, {"replay", "9", "--db", "a.sqlite", "--max-speed"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("starbench replay: no session 9 in a.sqlite"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");
}

TEST_F(ReplayProgram, ASpeedMustBePositive) {
  auto r = runProgram(dir_, {"replay", "1", "--db", "a.sqlite", "--speed", "0"});
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_NE(r.err.find("--speed 0 must be positive"), std::string::npos) << r.err;
}

// The star is lost for good after 20 s of the run: the session pauses with what it recorded, and
// its replay replays exactly that and then stops, saying so.
TEST(ReplayProgramUnfinished, AnUnfinishedSessionReplaysWhatItRecorded) {
  Workdir dir;
  dir.write("campaign.toml", kCampaign);
  dir.write("bench.toml",
            "[turntable]\nkind = \"sim\"\n[star_simulator]\nkind = \"sim\"\n[sensor]\nkind = \"sim\"\n"
            "[sensor.faults]\nstar_lost_during_ms = [[40000, 9000000]]\n");
  auto r = runProgram(dir, {"run", "campaign.toml", "--bench", "bench.toml", "--db", "a.sqlite", "--quiet"});
  ASSERT_EQ(r.exitCode, 1) << r.err;
  auto store = db::Store::openReadOnly(dir.file("a.sqlite"));
  ASSERT_TRUE(store);
  auto original = store->summary(1);
  ASSERT_TRUE(original);
  ASSERT_EQ(original->session.status, db::SessionStatus::Paused);
  ASSERT_GT(original->positionsComplete, 0);

  r = runProgram(dir, {"replay", "1", "--db", "a.sqlite", "--max-speed", "--quiet"});
  EXPECT_EQ(r.exitCode, 1);
  EXPECT_NE(r.err.find("note: session 1 is paused with"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("were replayed (the session is paused)"), std::string::npos) << r.err;
  auto replayed = store->summary(2);
  ASSERT_TRUE(replayed);
  EXPECT_EQ(replayed->positionsComplete, original->positionsComplete);
}

}  // namespace
}  // namespace sb::testing
