// Stop requests and resume: a stop after k positions then a resume gives the same positions and
// sample counts as an uninterrupted run; a stop-now between frames discards the position in flight.

#include <gtest/gtest.h>

#include <map>

#include "acquisition/runner.h"
#include "db/store.h"
#include "support/fake_instruments.h"
#include "support/runner_fixture.h"

namespace sb::acq {
namespace {

using namespace std::chrono_literals;

struct StoredView {
  // (sequence ordinal, position ordinal) -> (commanded outer, commanded inner, sample count)
  std::map<std::pair<std::int64_t, std::int64_t>, std::tuple<double, double, std::size_t>> positions;
  std::int64_t samples = 0;
};

StoredView view(const db::Store& store, db::SessionId session) {
  StoredView v;
  auto seqs = store.sequences(session);
  EXPECT_TRUE(seqs.has_value());
  for (const auto& s : *seqs) {
    for (const auto& p : s.positions) {
      if (p.position.record.status != db::PositionStatus::Complete) continue;
      const auto key = std::make_pair(s.sequence.info.ordinal, p.position.record.ordinal);
      EXPECT_EQ(v.positions.count(key), 0u) << "duplicated position";
      v.positions[key] = {p.position.record.commandedOuterDeg, p.position.record.commandedInnerDeg,
                          p.stats.count};
      v.samples += static_cast<std::int64_t>(p.stats.count);
    }
  }
  return v;
}

class ResumeTest : public ::testing::Test {
 protected:
  ResumeTest() : store_(sb::testing::openStore(dir_.file("store.sqlite"))) {}

  sb::testing::RunnerTempDir dir_;
  db::Store store_;
  BenchConfig bench_ = defaultBenchConfig();
  // Two sequences with a reference revisit, so resume crosses a sequence boundary.
  Plan plan_ = sb::testing::planFromText(
      sb::testing::scurveCampaignText(12, 6,
                                      "[reference]\nouter_deg = 0.0\ninner_deg = 0.0\nevery_positions = 5\n"
                                      "samples = 6\n") +
          "[[procedure]]\ntype = \"grid\"\nname = \"grid\"\nouter_min_deg = -1.0\nouter_max_deg = 1.0\n"
          "outer_step_deg = 1.0\ninner_min_deg = -1.0\ninner_max_deg = 1.0\ninner_step_deg = 1.0\nsamples = "
          "6\n"
          "approach = \"positive\"\novershoot_deg = 0.05\n",
      bench_);
};

TEST_F(ResumeTest, StopAfterKPositionsThenResumeEqualsAnUninterruptedRun) {
  ASSERT_EQ(plan_.sequences.size(), 2u);
  const int total = plan_.positionCount();
  ASSERT_GT(total, 12 + 9);  // reference revisits included

  // Uninterrupted, in a store of its own.
  StoredView reference;
  {
    sb::testing::RunnerTempDir otherDir;
    db::Store other = sb::testing::openStore(otherDir.file("whole.sqlite"));
    sb::testing::FakeBench fake;
    sb::testing::RecordingProgress progress;
    std::atomic<bool> stop{false};
    CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), other, progress, stop);
    auto outcome = runner.run(sb::testing::testSessionInfo());
    ASSERT_TRUE(outcome.has_value());
    ASSERT_EQ(outcome->status, db::SessionStatus::Completed);
    reference = view(other, outcome->session);
  }
  ASSERT_EQ(static_cast<int>(reference.positions.size()), total);

  for (int k : {1, 7, 16}) {
    SCOPED_TRACE(k);
    db::SessionId session = 0;
    {
      sb::testing::FakeBench fake;
      sb::testing::RecordingProgress progress;
      std::atomic<bool> stop{false};
      progress.onPositionDone = [&](const PositionDone&) {
        if (static_cast<int>(progress.positions.size()) == k) stop = true;
      };
      CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop);
      auto outcome = runner.run(sb::testing::testSessionInfo());
      ASSERT_TRUE(outcome.has_value());
      EXPECT_EQ(outcome->status, db::SessionStatus::Interrupted);
      EXPECT_EQ(outcome->positionsStored, k);
      session = outcome->session;
      EXPECT_EQ(fake.turntable.stops(), 1);       // axes stopped
      EXPECT_FALSE(fake.starSimulator.lampOn());  // lamp as the campaign says
      auto record = store_.session(session);
      ASSERT_TRUE(record.has_value());
      EXPECT_EQ(record->status, db::SessionStatus::Interrupted);
      EXPECT_EQ(store_.completedPositions(session)->size(), static_cast<std::size_t>(k));
    }
    {
      // A new process: new instruments, where the turntable was left is not known.
      sb::testing::FakeBench fake;
      sb::testing::RecordingProgress progress;
      std::atomic<bool> stop{false};
      CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop);
      auto outcome = runner.resume(session);
      ASSERT_TRUE(outcome.has_value()) << outcome.error().describe();
      EXPECT_EQ(outcome->status, db::SessionStatus::Completed);
      EXPECT_EQ(outcome->positionsSkipped, k);
      EXPECT_EQ(outcome->positionsStored, total - k);
      ASSERT_EQ(progress.started.size(), 1u);
      EXPECT_TRUE(progress.started[0].resumed);
      EXPECT_EQ(progress.started[0].positionsAlreadyDone, k);
      EXPECT_EQ(progress.finished[0].progress.positionsDone, total);
      // The first move of the resumed run is the approach detour of the first incomplete position.
      const PlannedPosition* first = nullptr;
      int seen = 0;
      for (const auto& s : plan_.sequences) {
        for (const auto& p : s.positions) {
          if (seen++ == k) first = &p;
        }
      }
      ASSERT_NE(first, nullptr);
      ASSERT_FALSE(fake.turntable.moves().empty());
      const auto& m0 = fake.turntable.moves().front();
      ASSERT_TRUE(m0.outerDeg.has_value());
      EXPECT_DOUBLE_EQ(*m0.outerDeg, *first->approachOuterDeg);
      EXPECT_EQ(progress.positions.front().position, first->ordinal);
    }
    const StoredView resumed = view(store_, session);
    EXPECT_EQ(resumed.positions, reference.positions);
    EXPECT_EQ(resumed.samples, reference.samples);
    EXPECT_EQ(store_.session(session)->status, db::SessionStatus::Completed);
  }
}

TEST_F(ResumeTest, AStopNowBetweenFramesDiscardsThePositionInFlight) {
  sb::testing::FakeBench fake;
  sb::testing::RecordingProgress progress;
  std::atomic<bool> stop{false};
  std::atomic<bool> stopNow{false};
  // The second signal while the third position is collecting its frames.
  fake.sensor.mutate = [&](devices::StarList&) {
    if (progress.positions.size() == 2) stop = stopNow = true;
  };
  RunnerOptions options;
  options.stopNow = &stopNow;
  CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop, options);
  auto outcome = runner.run(sb::testing::testSessionInfo());
  ASSERT_TRUE(outcome.has_value());
  EXPECT_EQ(outcome->status, db::SessionStatus::Interrupted);
  EXPECT_EQ(outcome->positionsStored, 2);
  auto summary = store_.summary(outcome->session);
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->positions, 2);  // nothing half-stored
  EXPECT_EQ(summary->samples, 12);
  auto events = store_.events(outcome->session);
  ASSERT_TRUE(events.has_value());
  bool aborted = false;
  for (const auto& e : *events) {
    if (e.event.kind == "stop_requested") {
      aborted = true;
      EXPECT_EQ(e.event.action, db::EventAction::Aborted);
      EXPECT_FALSE(e.positionId.has_value());
    }
  }
  EXPECT_TRUE(aborted);
  EXPECT_EQ(fake.turntable.stops(), 1);  // the axes stopped mid-position
}

TEST_F(ResumeTest, AFirstStopBetweenFramesFinishesThePositionInFlight) {
  sb::testing::FakeBench fake;
  sb::testing::RecordingProgress progress;
  std::atomic<bool> stop{false};
  std::atomic<bool> stopNow{false};
  fake.sensor.mutate = [&](devices::StarList&) {
    if (progress.positions.size() == 2) stop = true;
  };
  RunnerOptions options;
  options.stopNow = &stopNow;
  CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop, options);
  auto outcome = runner.run(sb::testing::testSessionInfo());
  ASSERT_TRUE(outcome.has_value());
  EXPECT_EQ(outcome->status, db::SessionStatus::Interrupted);
  EXPECT_EQ(outcome->positionsStored, 3);  // the third, in flight at the stop, is stored whole
  EXPECT_EQ(store_.summary(outcome->session)->samples, 18);
  EXPECT_EQ(fake.turntable.stops(), 1);
}

TEST_F(ResumeTest, AStopBeforeTheFirstPositionStoresNothing) {
  sb::testing::FakeBench fake;
  sb::testing::RecordingProgress progress;
  std::atomic<bool> stop{true};
  CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop);
  auto outcome = runner.run(sb::testing::testSessionInfo());
  ASSERT_TRUE(outcome.has_value());
  EXPECT_EQ(outcome->status, db::SessionStatus::Interrupted);
  EXPECT_EQ(outcome->positionsStored, 0);
  EXPECT_TRUE(fake.turntable.moves().empty());
  auto events = store_.events(outcome->session);
  ASSERT_TRUE(events.has_value());
  ASSERT_EQ(events->size(), 1u);
  EXPECT_EQ(events->front().event.kind, "stop_requested");
  EXPECT_EQ(events->front().event.device, "runner");
  EXPECT_EQ(events->front().event.action, db::EventAction::Aborted);
  EXPECT_EQ(store_.session(outcome->session)->statusReason, "stop requested by the operator");
}

TEST_F(ResumeTest, AResumeOfAnotherPlanIsRefused) {
  db::SessionId session = 0;
  {
    sb::testing::FakeBench fake;
    sb::testing::RecordingProgress progress;
    std::atomic<bool> stop{false};
    progress.onPositionDone = [&](const PositionDone&) { stop = true; };
    CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop);
    auto outcome = runner.run(sb::testing::testSessionInfo());
    ASSERT_TRUE(outcome.has_value());
    session = outcome->session;
  }
  Plan other = sb::testing::planFromText(sb::testing::scurveCampaignText(4, 6), bench_);
  other.sequences[0].name = "something-else";
  sb::testing::FakeBench fake;
  sb::testing::RecordingProgress progress;
  std::atomic<bool> stop{false};
  CampaignRunner runner(other, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop);
  auto outcome = runner.resume(session);
  ASSERT_FALSE(outcome.has_value());
  EXPECT_EQ(outcome.error().code, Errc::InvalidArgument);
  EXPECT_NE(outcome.error().message.find("not made from this plan"), std::string::npos);
  EXPECT_TRUE(fake.turntable.moves().empty());
}

TEST_F(ResumeTest, ResumingAPausedSessionMeasuresTheFailedPositionAgain) {
  db::SessionId session = 0;
  {
    sb::testing::FakeBench fake;
    fake.starSimulator.lampFailureAtWait = 3;  // at position 1
    sb::testing::RecordingProgress progress;
    std::atomic<bool> stop{false};
    CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop);
    auto outcome = runner.run(sb::testing::testSessionInfo());
    ASSERT_TRUE(outcome.has_value());
    ASSERT_EQ(outcome->status, db::SessionStatus::Paused);
    session = outcome->session;
  }
  sb::testing::FakeBench fake;
  sb::testing::RecordingProgress progress;
  std::atomic<bool> stop{false};
  CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake), store_, progress, stop);
  auto outcome = runner.resume(session);
  ASSERT_TRUE(outcome.has_value()) << outcome.error().describe();
  EXPECT_EQ(outcome->status, db::SessionStatus::Completed);
  EXPECT_EQ(outcome->positionsSkipped, 1);
  auto summary = store_.summary(session);
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->positionsComplete, plan_.positionCount());
  EXPECT_EQ(summary->positionsFailed, 0);  // the failed row was measured again in place
  EXPECT_EQ(summary->samples, plan_.sampleCount());
}

}  // namespace
}  // namespace sb::acq
