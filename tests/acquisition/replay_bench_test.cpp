// The replayed instruments (acquisition/replay_bench.h) over a session written by hand: the moves
// the session recorded are accepted with their settle time and encoder readings, the frames come
// back shifted onto the replay's clock (a frame-counter gap as star lists with no star), and a move
// or a magnitude the session did not record is refused, naming it.

#include "acquisition/replay_bench.h"

#include <gtest/gtest.h>

#include <variant>

#include "db/session_writer.h"
#include "db/store.h"
#include "support/runner_fixture.h"

namespace sb::acq {
namespace {

using devices::Nanos;
using std::chrono::milliseconds;

db::SampleRecord sample(std::int64_t index, std::uint32_t counter, std::int64_t hostNs) {
  db::SampleRecord s;
  s.index = index;
  s.frameCounter = counter;
  s.sensorTimeUs = static_cast<std::uint64_t>(hostNs / 1000);
  s.hostTimeNs = hostNs;
  s.exposureUs = 1000;
  s.starCount = 1;
  s.xPx = 500.25 + static_cast<double>(index);
  s.yPx = 511.5;
  return s;
}

class ReplayBenchTest : public ::testing::Test {
 protected:
  void SetUp() override {
    path_ = dir_.file("s.sqlite").string();
    auto store = db::Store::open(path_);
    ASSERT_TRUE(store) << store.error().message;
    db::SessionInfo info;
    info.campaignText = "[campaign]\n";
    info.turntableIdn = "TT,1";
    auto session = store->createSession(info);
    ASSERT_TRUE(session);
    auto sequence = store->addSequence(db::SequenceInfo{*session, 0, "scan", "outer", "{}"});
    ASSERT_TRUE(sequence);
    auto writer = db::SessionWriter::open(path_, *session);
    ASSERT_TRUE(writer);
    db::PositionBatch batch;
    batch.position.sequenceId = *sequence;
    batch.position.commandedOuterDeg = 1.0;
    batch.position.readbackOuterDeg = 1.00001;
    batch.position.starMagnitude = 4.0;
    batch.position.settleTimeNs = 300'000'000;
    batch.position.startedHostNs = 10'000'000'000;
    batch.position.finishedHostNs = 12'000'000'000;
    // Frames 7 and 9 were stored, frame 8 was not (rejected the first time).
    batch.samples = {sample(0, 7, 11'000'000'000), sample(1, 9, 11'400'000'000)};
    ASSERT_TRUE((*writer)->writePosition(std::move(batch)));
    ASSERT_TRUE((*writer)->close());
    ASSERT_TRUE(store->setSessionStatus(*session, db::SessionStatus::Completed, ""));
    ASSERT_TRUE(store->releaseSession(*session));
  }
  sb::testing::RunnerTempDir dir_;
  std::string path_;
};

TEST_F(ReplayBenchTest, AnswersFromTheRecordOnTheReplaysClock) {
  devices::SimulatedClock clock(Nanos{5'000'000'000});
  auto bench = ReplayBench::open(path_, 1, clock, BenchConfig{});
  ASSERT_TRUE(bench) << bench.error().message;
  auto turntable = (*bench)->takeTurntable();
  auto link = (*bench)->takeSensor();
  EXPECT_EQ(*turntable->identify(), "TT,1");

  auto moved = turntable->move(1.0, std::nullopt);
  ASSERT_TRUE(moved) << moved.error().message;
  EXPECT_EQ(moved->settleTime(), Nanos{300'000'000});
  EXPECT_EQ(moved->outer->encoderDeg, 1.00001);
  // The position began at 10 s recorded, 5 s replayed; the first exposure started 0.7 s after the
  // settle there, which the replay does not wait for: with no clock estimate the runner dates it
  // from its arrival (- exposure - latency bound), and the frames come so that it starts 1 ms
  // after now (5.3 s), allowing a 50 ms bound: 5.3 + 0.001 + exposure 0.001 + 0.050 = 5.352 s.
  link->discardPending();
  auto first = link->next(std::chrono::seconds(10));
  ASSERT_TRUE(first);
  EXPECT_EQ(first->arrivedAt, Nanos{5'352'000'000});
  const auto& list = std::get<devices::StarList>(first->frame);
  EXPECT_EQ(list.frameCounter, 7u);
  EXPECT_EQ(list.stars.at(0).xPx, 500.25);
  auto gap = link->next(std::chrono::seconds(10));
  ASSERT_TRUE(gap);
  EXPECT_EQ(std::get<devices::StarList>(gap->frame).frameCounter, 8u);
  EXPECT_TRUE(std::get<devices::StarList>(gap->frame).stars.empty());
  EXPECT_EQ(gap->arrivedAt, Nanos{5'552'000'000});
  auto last = link->next(std::chrono::seconds(10));
  ASSERT_TRUE(last);
  EXPECT_EQ(std::get<devices::StarList>(last->frame).frameCounter, 9u);
  EXPECT_EQ((*bench)->positionsReplayed(), 1u);
  // Nothing more: a silent sensor.
  auto none = link->next(milliseconds(100));
  ASSERT_FALSE(none);
  EXPECT_EQ(none.error().code, Errc::Timeout);
}

TEST_F(ReplayBenchTest, AMoveTheSessionNeverRecordedIsRefusedNamingIt) {
  devices::SimulatedClock clock;
  auto bench = ReplayBench::open(path_, 1, clock, BenchConfig{});
  ASSERT_TRUE(bench);
  auto turntable = (*bench)->takeTurntable();
  auto moved = turntable->move(20.0, 0.0);
  ASSERT_FALSE(moved);
  EXPECT_EQ(moved.error().code, Errc::DeviceRefused);
  EXPECT_NE(
      moved.error().message.find("no recorded position at outer 20.00000, inner 0.00000 deg; the next it "
                                 "recorded is scan position 0 at outer 1.00000, inner 0.00000 deg"),
      std::string::npos)
      << moved.error().message;
  // An approach leg to the recorded position is a move like any other.
  EXPECT_TRUE(turntable->move(0.99, 0.0));
}

TEST_F(ReplayBenchTest, AMagnitudeTheSessionDidNotRunAtIsRefused) {
  devices::SimulatedClock clock;
  auto bench = ReplayBench::open(path_, 1, clock, BenchConfig{});
  ASSERT_TRUE(bench);
  auto star = (*bench)->takeStarSimulator();
  EXPECT_TRUE(star->setMagnitude(4.0));
  auto refused = star->setMagnitude(5.0);
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("magnitude 5.00 was not recorded (the session ran at 4.00)"),
            std::string::npos);
}

TEST_F(ReplayBenchTest, NoSuchSessionIsNotFound) {
  devices::SimulatedClock clock;
  auto bench = ReplayBench::open(path_, 7, clock, BenchConfig{});
  ASSERT_FALSE(bench);
  EXPECT_EQ(bench.error().code, Errc::NotFound);
  EXPECT_NE(bench.error().message.find("no session 7"), std::string::npos) << bench.error().message;
}

}  // namespace
}  // namespace sb::acq
