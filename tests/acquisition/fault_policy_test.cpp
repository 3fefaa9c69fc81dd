// The fault policy as a pure function, then each injected fault on the fake bench and what the
// events table says the runner did about it.

#include "acquisition/fault_policy.h"

#include <fmt/core.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "acquisition/runner.h"
#include "db/store.h"
#include "support/fake_instruments.h"
#include "support/runner_fixture.h"

namespace sb::acq {
namespace {

using namespace std::chrono_literals;

FaultContext context(Device device, Errc code, int deviceCode = 0, int attempt = 1) {
  FaultContext c;
  c.device = device;
  c.operation = Operation::Move;
  c.error = Error{code, "something went wrong", deviceCode};
  c.attempt = attempt;
  c.maxAttempts = 3;
  return c;
}

TEST(FaultPolicy, TransientLinkErrorsRetryThePositionUpToMaxAttempts) {
  for (Errc code : {Errc::Timeout, Errc::Protocol, Errc::Disconnected}) {
    auto d = classifyFault(context(Device::Turntable, code, 0, 1));
    EXPECT_EQ(d.action, FaultAction::Retry);
    EXPECT_EQ(d.eventAction, db::EventAction::Retried);
    d = classifyFault(context(Device::Sensor, code, 0, 2));
    EXPECT_EQ(d.action, FaultAction::Retry);
    d = classifyFault(context(Device::StarSimulator, code, 0, 3));
    EXPECT_EQ(d.action, FaultAction::Pause);
    EXPECT_EQ(d.kind, FaultKind::RepeatedFailures);
  }
  EXPECT_EQ(classifyFault(context(Device::Turntable, Errc::Timeout)).kind, FaultKind::Timeout);
  EXPECT_EQ(classifyFault(context(Device::Turntable, Errc::Protocol)).kind, FaultKind::ProtocolError);
  EXPECT_EQ(classifyFault(context(Device::Sensor, Errc::Disconnected)).kind, FaultKind::Disconnected);
}

TEST(FaultPolicy, AnAxisFaultIsClearedAndThePositionRepeatedOnce) {
  auto c = context(Device::Turntable, Errc::DeviceFault, kAxisInFaultCode);
  c.facts.faultedAxis = devices::Axis::Inner;
  auto d = classifyFault(c);
  EXPECT_EQ(d.action, FaultAction::ClearAxisAndRepeat);
  EXPECT_EQ(d.eventAction, db::EventAction::Repeated);
  EXPECT_EQ(d.kind, FaultKind::AxisFault);
  EXPECT_NE(d.reason.find("inner"), std::string::npos);
  c.axisFaultsCleared = 1;
  c.attempt = 2;
  d = classifyFault(c);
  EXPECT_EQ(d.action, FaultAction::Pause);
  EXPECT_EQ(d.kind, FaultKind::RepeatedFailures);
  // A refused move with 201 (the axis was already in fault) is the same fault.
  EXPECT_EQ(classifyFault(context(Device::Turntable, Errc::DeviceRefused, 201)).action,
            FaultAction::ClearAxisAndRepeat);
}

TEST(FaultPolicy, ConditionsNoRetryCuresPauseTheSession) {
  auto d = classifyFault(context(Device::StarSimulator, Errc::DeviceFault, kLampFailureCode));
  EXPECT_EQ(d.action, FaultAction::Pause);
  EXPECT_EQ(d.kind, FaultKind::LampFailure);
  EXPECT_EQ(d.eventAction, db::EventAction::Paused);
  d = classifyFault(context(Device::StarSimulator, Errc::DeviceRefused, kOverTemperatureCode));
  EXPECT_EQ(d.kind, FaultKind::OverTemperature);
  EXPECT_EQ(d.action, FaultAction::Pause);
  d = classifyFault(context(Device::Turntable, Errc::DeviceRefused, kEmergencyStopCode));
  EXPECT_EQ(d.kind, FaultKind::EmergencyStop);
  EXPECT_EQ(d.action, FaultAction::Pause);
  // Facts read back win over the error value: a move that timed out during an emergency stop.
  auto c = context(Device::Turntable, Errc::Timeout);
  c.facts.emergencyStop = true;
  EXPECT_EQ(classifyFault(c).kind, FaultKind::EmergencyStop);
  auto s = context(Device::StarSimulator, Errc::Timeout);
  s.facts.lampFailure = true;
  EXPECT_EQ(classifyFault(s).kind, FaultKind::LampFailure);
  // A refused command the policy has no rule for is not retried blindly.
  d = classifyFault(context(Device::Turntable, Errc::DeviceRefused, -222));
  EXPECT_EQ(d.action, FaultAction::Pause);
  EXPECT_EQ(d.kind, FaultKind::Refused);
}

TEST(FaultPolicy, StopAbortsAndAStoreErrorFails) {
  auto c = context(Device::Sensor, Errc::Timeout);
  c.stopRequested = true;
  auto d = classifyFault(c);
  EXPECT_EQ(d.action, FaultAction::Abort);
  EXPECT_EQ(d.eventAction, db::EventAction::Aborted);
  EXPECT_EQ(classifyFault(context(Device::Runner, Errc::Aborted)).action, FaultAction::Abort);
  d = classifyFault(context(Device::Store, Errc::Storage));
  EXPECT_EQ(d.action, FaultAction::Fail);
  EXPECT_EQ(d.kind, FaultKind::StoreError);
}

TEST(FaultPolicy, TooFewValidSamplesRetriesThenPauses) {
  auto c = context(Device::Sensor, Errc::NotUsable);
  c.operation = Operation::Sampling;
  auto d = classifyFault(c);
  EXPECT_EQ(d.action, FaultAction::Retry);
  EXPECT_EQ(d.kind, FaultKind::TooFewSamples);
  c.attempt = 3;
  EXPECT_EQ(classifyFault(c).action, FaultAction::Pause);
  // NotUsable elsewhere is not a sampling shortfall.
  EXPECT_EQ(classifyFault(context(Device::Sensor, Errc::NotUsable)).action, FaultAction::Pause);
}

TEST(FaultPolicy, NamesForTheEventsTable) {
  EXPECT_EQ(toString(Device::StarSimulator), "star_simulator");
  EXPECT_EQ(toString(Device::Turntable), "turntable");
  EXPECT_EQ(toString(Operation::WaitStable), "wait_stable");
  EXPECT_EQ(toString(FaultAction::ClearAxisAndRepeat), "clear_axis_and_repeat");
}

// ---- injected faults on the fake bench ----------------------------------------------------------

class InjectedFaults : public ::testing::Test {
 protected:
  InjectedFaults()
      : store_(sb::testing::openStore(dir_.file("store.sqlite"))),
        plan_(sb::testing::planFromText(sb::testing::scurveCampaignText(6, 5), bench_)) {}

  RunOutcome run() {
    CampaignRunner runner(plan_, bench_, sb::testing::instrumentsOf(fake_), store_, progress_, stop_);
    auto outcome = runner.run(sb::testing::testSessionInfo());
    EXPECT_TRUE(outcome.has_value()) << outcome.error().describe();
    return outcome.value_or(RunOutcome{});
  }

  std::vector<db::StoredEvent> events(db::SessionId session, const std::string& kind) {
    auto all = store_.events(session);
    EXPECT_TRUE(all.has_value());
    std::vector<db::StoredEvent> out;
    for (const auto& e : *all) {
      if (e.event.kind == kind) out.push_back(e);
    }
    return out;
  }

  std::vector<db::PositionSummary> positions(db::SessionId session) {
    auto seqs = store_.sequences(session);
    EXPECT_TRUE(seqs.has_value());
    return seqs->empty() ? std::vector<db::PositionSummary>{} : seqs->front().positions;
  }

  sb::testing::RunnerTempDir dir_;
  db::Store store_;
  BenchConfig bench_ = defaultBenchConfig();
  Plan plan_;
  sb::testing::FakeBench fake_;
  sb::testing::RecordingProgress progress_;
  std::atomic<bool> stop_{false};
};

TEST_F(InjectedFaults, AReplyTimeoutRetriesThePosition) {
  // Move 1 is the approach detour, move 2 position 0, move 4 position 2.
  fake_.turntable.moveErrors[4] = Error{Errc::Timeout, "turntable: no reply to AX1:POS within 100 ms"};
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Completed);
  const auto e = events(outcome.session, "timeout");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].event.device, "turntable");
  EXPECT_EQ(e[0].event.action, db::EventAction::Retried);
  const auto stored = positions(outcome.session);
  ASSERT_EQ(stored.size(), 6u);
  EXPECT_EQ(stored[2].position.record.attempts, 2);
  ASSERT_TRUE(e[0].positionId.has_value());
  EXPECT_EQ(*e[0].positionId, stored[2].position.id);
  EXPECT_EQ(stored[2].stats.count, 5u);
  // The retry re-approaches from below: the detour is made again after the failed move.
  const auto& moves = fake_.turntable.moves();
  const bool detoured = std::any_of(moves.begin() + 2, moves.end(), [&](const auto& m) {
    return m.outerDeg && std::abs(*m.outerDeg - (stored[2].position.record.commandedOuterDeg - 0.01)) < 1e-9;
  });
  EXPECT_TRUE(detoured);
  ASSERT_EQ(progress_.faults.size(), 1u);
  EXPECT_EQ(progress_.faults[0].action, db::EventAction::Retried);
  // Beside the fault: where both axes are going; the fake's stay where move 3 left them.
  const auto targets = events(outcome.session, "axis_targets");
  ASSERT_EQ(targets.size(), 1u);
  EXPECT_EQ(targets[0].event.device, "turntable");
  EXPECT_EQ(targets[0].event.severity, db::Severity::Info);
  EXPECT_EQ(
      targets[0].event.message,
      fmt::format("after the failed move: outer axis going to {:.5f} deg; inner axis going to 0.00000 deg",
                  plan_.sequences[0].positions[1].outerDeg));
  EXPECT_EQ(targets[0].positionId, e[0].positionId);
  EXPECT_EQ(fake_.turntable.targetQueries(), 2);
}

TEST_F(InjectedFaults, AFollowingErrorClearsTheAxisAndRepeatsThePosition) {
  fake_.turntable.followingErrorAtMove[3] = devices::Axis::Outer;
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Completed);
  const auto e = events(outcome.session, "axis_fault");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].event.device, "turntable");
  EXPECT_EQ(e[0].event.action, db::EventAction::Repeated);
  EXPECT_NE(e[0].event.message.find("outer"), std::string::npos);
  EXPECT_EQ(fake_.turntable.clears(), 1);
  EXPECT_EQ(positions(outcome.session).size(), 6u);
  EXPECT_EQ(positions(outcome.session)[1].position.record.attempts, 2);
}

TEST_F(InjectedFaults, ASecondFollowingErrorAtThePositionPausesTheSession) {
  fake_.turntable.followingErrorAtMove[3] = devices::Axis::Outer;
  fake_.turntable.followingErrorAtMove[5] = devices::Axis::Outer;  // the repeat's final move
  fake_.turntable.followingErrorAtMove[4] = devices::Axis::Outer;  // or its detour
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Paused);
  EXPECT_EQ(events(outcome.session, "repeated_failures").size(), 1u);
  auto session = store_.session(outcome.session);
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->status, db::SessionStatus::Paused);
  EXPECT_NE(session->statusReason.find("axis fault"), std::string::npos);
  // Position 0 is kept; position 1 is stored as failed, with its events.
  const auto stored = positions(outcome.session);
  ASSERT_EQ(stored.size(), 2u);
  EXPECT_EQ(stored[0].position.record.status, db::PositionStatus::Complete);
  EXPECT_EQ(stored[1].position.record.status, db::PositionStatus::Failed);
  auto done = store_.completedPositions(outcome.session);
  ASSERT_TRUE(done.has_value());
  EXPECT_EQ(done->size(), 1u);
}

TEST_F(InjectedFaults, LostStarFramesAreCountedAndSkipped) {
  fake_.sensor.mutate = [](devices::StarList& list) {
    if (list.frameCounter % 4 == 1) list.stars.clear();
  };
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Completed);
  EXPECT_GT(outcome.framesRejected, 0);
  const auto e = events(outcome.session, "no_star");
  ASSERT_FALSE(e.empty());
  for (const auto& x : e) {
    EXPECT_EQ(x.event.device, "sensor");
    EXPECT_EQ(x.event.action, db::EventAction::Ignored);
    EXPECT_TRUE(x.positionId.has_value());
  }
  for (const auto& p : positions(outcome.session)) EXPECT_EQ(p.stats.count, 5u);
  auto summary = store_.summary(outcome.session);
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->samples, 30);
}

TEST_F(InjectedFaults, ASecondStarMakesTheFrameInvalid) {
  fake_.sensor.mutate = [](devices::StarList& list) {
    if (list.frameCounter % 3 == 0 && !list.stars.empty()) {
      auto extra = list.stars.front();
      extra.xPx += 12.0;
      list.stars.push_back(extra);
    }
  };
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Completed);
  const auto e = events(outcome.session, "multiple_stars");
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(e[0].event.action, db::EventAction::Ignored);
  auto summary = store_.summary(outcome.session);
  ASSERT_TRUE(summary.has_value());
  EXPECT_EQ(summary->samples, 30);
  // Every stored sample is a one-star frame.
  for (const auto& p : positions(outcome.session)) {
    auto samples = store_.samples(p.position.id);
    ASSERT_TRUE(samples.has_value());
    for (const auto& s : *samples) EXPECT_EQ(s.starCount, 1u);
  }
}

TEST_F(InjectedFaults, AStarLostForGoodRetriesThenPauses) {
  fake_.sensor.mutate = [this](devices::StarList& list) {
    if (fake_.turntable.outerDeg() > 0.001) list.stars.clear();  // from position 3 on
  };
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Paused);
  const auto retries = events(outcome.session, "too_few_samples");
  ASSERT_EQ(retries.size(), 2u);
  EXPECT_EQ(retries[0].event.action, db::EventAction::Retried);
  const auto paused = events(outcome.session, "repeated_failures");
  ASSERT_EQ(paused.size(), 1u);
  EXPECT_EQ(paused[0].event.action, db::EventAction::Paused);
  EXPECT_EQ(store_.completedPositions(outcome.session)->size(), 3u);
}

TEST_F(InjectedFaults, ASilentSensorIsATimeoutAndThePositionIsRetried) {
  // Silent for 1.5 s in the middle of a position (frame timeout: 1 s).
  fake_.sensor.silence = std::make_pair(devices::Nanos{8s}, devices::Nanos{9500ms});
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Completed);
  const auto e = events(outcome.session, "timeout");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].event.device, "sensor");
  EXPECT_EQ(e[0].event.action, db::EventAction::Retried);
  EXPECT_EQ(positions(outcome.session).size(), 6u);
}

TEST_F(InjectedFaults, ALampFailurePausesTheSessionWithTheReason) {
  // waitStable call 1 is the set-up, call k+1 position k.
  fake_.starSimulator.lampFailureAtWait = 4;
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Paused);
  const auto e = events(outcome.session, "lamp_failure");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].event.device, "star_simulator");
  EXPECT_EQ(e[0].event.action, db::EventAction::Paused);
  auto session = store_.session(outcome.session);
  ASSERT_TRUE(session.has_value());
  EXPECT_EQ(session->status, db::SessionStatus::Paused);
  EXPECT_NE(session->statusReason.find("lamp failure"), std::string::npos);
  EXPECT_EQ(store_.completedPositions(outcome.session)->size(), 2u);
  EXPECT_EQ(fake_.turntable.stops(), 1);  // axes stopped
}

TEST_F(InjectedFaults, AnEmergencyStopPausesTheSession) {
  fake_.turntable.emergencyStop = true;
  const auto outcome = run();
  EXPECT_EQ(outcome.status, db::SessionStatus::Paused);
  const auto e = events(outcome.session, "emergency_stop");
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].event.action, db::EventAction::Paused);
  EXPECT_TRUE(store_.completedPositions(outcome.session)->empty());
}

TEST(FaultKind, IsStoredByItsName) {
  for (const auto* name :
       {"stop_requested", "store_error",       "emergency_stop",   "lamp_failure",     "over_temperature",
        "axis_fault",     "repeated_failures", "timeout",          "protocol_error",   "disconnected",
        "io_error",       "too_few_samples",   "refused",          "unexpected_error", "clear_fault_failed",
        "stop_failed",    "lamp_off_failed",   "link_reconnected", "link_resync",      "axis_targets"}) {
    const auto kind = faultKindFromString(name);
    ASSERT_TRUE(kind) << name;
    EXPECT_EQ(toString(*kind), name);
  }
  EXPECT_EQ(faultKindFromString("no_star"), std::nullopt);  // a rejection, not a fault
}

}  // namespace
}  // namespace sb::acq
