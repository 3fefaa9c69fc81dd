#include "acquisition/runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <span>
#include <variant>
#include <vector>

#include "acquisition/fault_policy.h"
#include "acquisition/position_sampler.h"
#include "acquisition/settle_lead.h"
#include "db/session_writer.h"
#include "device_records.h"
#include "fault_handling.h"
#include "position_motion.h"
#include "resume_match.h"
#include "runner_step.h"
#include "session_end.h"

namespace sb::acq {

using devices::Axis;
using devices::Nanos;

Status RunnerOptions::validate() const {
  if (starListLatencyBound.count() < 0) {
    return fail(Errc::InvalidArgument, "runner options: starListLatencyBound must not be negative");
  }
  if (frameTimeout.count() < 0) {
    return fail(Errc::InvalidArgument, "runner options: frameTimeout must not be negative (0 = the bench's)");
  }
  if (stopPollInterval.count() <= 0) {
    return fail(Errc::InvalidArgument, "runner options: stopPollInterval must be positive");
  }
  return {};
}

namespace {

// The frames after a passing settle test judged for the ringing the test let pass: the window's
// 2W and as many again, over the last 200 positions. A frame skipped for nothing costs its time
// until it is kept again; a ringing frame kept costs its variance in every sample of the
// position: the limits were measured on the served and the severe benches (docs/figures.md,
// "What the test cannot see").
SettleLeadSettings settleLeadSettings(const AdaptiveSettling& test) {
  SettleLeadSettings s;
  const int window = 2 * test.windowFrames;
  s.indices = 2 * window;
  s.memory = 200;
  s.skipZ = 1.5;
  s.keepZ = 1.0;
  s.minimum = test.keepTestFrames ? 0 : window;
  return s;
}

// The sensor's frame timeout at a position: the runner's option, else the bench's, else 1 s.
Nanos frameTimeoutOf(const RunnerOptions& options, const BenchConfig& bench) {
  const Nanos t =
      options.frameTimeout.count() > 0 ? Nanos(options.frameTimeout) : Nanos(bench.sensor.frameTimeout);
  return t > Nanos{0} ? t : Nanos(std::chrono::seconds(1));
}

SamplerSettings samplerSettings(const CampaignConfig& campaign, const RunnerOptions& options,
                                const BenchConfig& bench) {
  SamplerSettings s;
  s.validation = campaign.validation;
  s.discardEarlyExposures = campaign.settling.discardEarlyExposures;
  s.starListLatencyBound = options.starListLatencyBound;
  s.frameTimeout = frameTimeoutOf(options, bench);
  s.stopPollInterval = options.stopPollInterval;
  s.storeWindows = options.storeWindows;
  s.storeHealth = options.storeHealth;
  s.stopNow = options.stopNow;
  return s;
}

std::string scannedAxisName(const PlannedSequence& s) {
  if (s.scannedAxis) return devices::axisName(*s.scannedAxis);
  return "both";
}

}  // namespace

// One run's state. Lives for one call of run() / resume().
struct CampaignRunner::Impl {
  CampaignRunner& r;
  db::SessionId session = 0;
  std::unique_ptr<db::SessionWriter> writer;
  std::map<int, db::SequenceId> sequenceIds;  // plan sequence index -> row id
  std::set<db::PositionKey> complete;
  ProgressTracker tracker;
  RunOutcome outcome;
  PositionSampler sampler;
  PositionMotion motion;
  FaultHandling faults;
  SessionEnd end;
  std::vector<db::EventRecord> sessionEvents;  // not tied to a stored position

  // Per attempt, reset by measure() (the sampler's counts too).
  Nanos lastSettle{0};
  std::optional<db::SettleDecisionRecord> lastDecision;
  // Adaptive settling's per-frame noise: the sample std of the run's recent positions.
  std::deque<double> recentNoisePx;
  // Adaptive settling's look at the frames after a passing test, and the lead the last stored
  // position used (-1 before the first); the attempt's own, and its change as a line to log.
  SettleLeadLearner settleLead;
  int settleLeadStored = -1;
  int settleLeadUsed = 0;
  std::string settleLeadNote;

  explicit Impl(CampaignRunner& runner)
      : r(runner),
        tracker(runner.plan_.positionCount(), runner.plan_.sampleCount(),
                estimateDuration(runner.plan_, runner.bench_).total()),
        sampler(runner.instruments_.sensor, runner.instruments_.clock,
                samplerSettings(runner.plan_.campaign, runner.options_, runner.bench_)),
        motion(runner.instruments_.turntable, runner.instruments_.starSimulator, runner.instruments_.clock,
               runner.plan_.campaign.settling),
        faults(runner.instruments_, runner.plan_.campaign.validation.maxAttemptsPerPosition),
        end(runner.instruments_, runner.store_, runner.plan_.campaign.finalLamp),
        settleLead(settleLeadSettings(runner.plan_.campaign.settling.adaptive)) {}

  devices::Clock& clock() { return r.instruments_.clock; }
  Nanos now() { return clock().now(); }
  Seconds nowS() { return std::chrono::duration_cast<Seconds>(now()); }
  bool stopRequested() const { return r.stop_.load(std::memory_order_relaxed) || stopNowRequested(); }
  bool stopNowRequested() const {
    return r.options_.stopNow != nullptr && r.options_.stopNow->load(std::memory_order_relaxed);
  }
  ProgressSnapshot snapshot() { return tracker.snapshot(nowS()); }

  db::EventRecord event(db::Severity severity, std::string_view kind, std::string device, std::string message,
                        db::EventAction action) {
    return eventAt(now(), severity, kind, std::move(device), std::move(message), action);
  }

  void reportFault(const db::EventRecord& e, int sequence, int position) {
    tracker.fault();
    ++outcome.faults;
    r.progress_.fault(FaultReported{sequence, position, e.kind, e.device, e.message, e.action, snapshot()});
  }

  // ---- set-up ------------------------------------------------------------------------------

  Step<void> setUpInstruments() {
    auto& tt = r.instruments_.turntable;
    auto& ss = r.instruments_.starSimulator;
    const CampaignConfig& c = r.plan_.campaign;
    if (r.options_.applyProfiles) {
      if (auto s = tt.setProfile(Axis::Outer, r.bench_.turntable.outer.profile); !s) {
        return fault(Device::Turntable, Operation::Setup, s.error());
      }
      if (auto s = tt.setProfile(Axis::Inner, r.bench_.turntable.inner.profile); !s) {
        return fault(Device::Turntable, Operation::Setup, s.error());
      }
    }
    if (auto s = ss.setMagnitude(c.starMagnitude); !s)
      return fault(Device::StarSimulator, Operation::Setup, s.error());
    if (auto s = ss.setBand(c.band); !s) return fault(Device::StarSimulator, Operation::Setup, s.error());
    if (auto s = ss.setLamp(true); !s) return fault(Device::StarSimulator, Operation::Setup, s.error());
    if (c.settling.waitStarStable) {
      if (auto w = ss.waitStable(c.settling.starStableTimeout); !w) {
        return fault(Device::StarSimulator, Operation::WaitStable, w.error());
      }
    }
    return {};
  }

  // ---- one position ------------------------------------------------------------------------

  Step<db::PositionBatch> measure(const PlannedSequence& seq, const PlannedPosition& pos) {
    sampler.reset();
    lastSettle = Nanos{0};
    lastDecision.reset();
    settleLeadNote.clear();
    return measureAttempt(seq, pos);
  }

  db::PositionRecord positionRecord(const PlannedSequence& seq, const PlannedPosition& pos,
                                    const devices::StarSimulatorState& star, Nanos started) const {
    db::PositionRecord p;
    p.sequenceId = sequenceIds.at(seq.index);
    p.ordinal = pos.ordinal;
    p.commandedOuterDeg = pos.outerDeg;
    p.commandedInnerDeg = pos.innerDeg;
    p.readbackOuterDeg = motion.readbackOuterDeg;
    p.readbackInnerDeg = motion.readbackInnerDeg;
    p.starMagnitude = star.magnitude;
    p.starBandLoNm = star.band.loNm;
    p.starBandHiNm = star.band.hiNm;
    p.starStatusBits = star.status.bits();
    p.settleTimeNs = lastSettle.count();
    p.startedHostNs = started.count();
    return p;
  }

  Step<db::PositionBatch> measureAttempt(const PlannedSequence& seq, const PlannedPosition& pos) {
    auto& link = r.instruments_.sensor;
    const Nanos started = now();
    auto moved = motion.moveTo(pos);
    if (!moved) return tl::unexpected(moved.error());
    lastSettle = moved->settleTime();
    auto cut = motion.settle(*moved);
    if (!cut) return tl::unexpected(cut.error());
    auto state = r.instruments_.starSimulator.state();
    if (!state) return fault(Device::StarSimulator, Operation::Query, state.error());

    db::PositionBatch batch;
    batch.position = positionRecord(seq, pos, *state, started);
    const std::string where = fmt::format("{} position {}", seq.name, pos.ordinal);
    const SettlingPolicy& settling = r.plan_.campaign.settling;
    if (settling.mode == SettleMode::Adaptive) {
      const AdaptiveSettling& test = settling.adaptive;
      settleLeadUsed = settleLead.leadFrames();
      const SettleRequest request{test, moved->settledAt, noiseEstimate(), settleLeadUsed};
      auto decision = sampler.collectSettled(pos.samples, *cut, request, where, batch);
      if (!decision) return tl::unexpected(decision.error());
      if (settleLeadUsed != settleLeadStored) {
        settleLeadNote = settleLeadStored < 0 ? settleLeadStart(where)
                                              : settleLeadChange(where, settleLeadStored, settleLeadUsed);
        batch.events.push_back(
            event(db::Severity::Info, "settle_lead", "runner", settleLeadNote, db::EventAction::None));
      }
      if (decision->outcome == db::SettleOutcome::Capped) {
        batch.events.push_back(event(
            db::Severity::Warning, "settle_capped", "runner",
            fmt::format("{}: the centroid had not settled after {} ms ({} frames looked at, score {:.2f}); "
                        "measured anyway",
                        where, settling.adaptive.maxSettle.count(), decision->framesLookedAt,
                        decision->statistic.value_or(0.0)),
            db::EventAction::None));
      }
      batch.settle = *decision;
      lastDecision = *decision;
    } else if (auto s = sampler.collect(pos.samples, *cut, where, batch); !s) {
      return tl::unexpected(s.error());
    }
    const Nanos finished = now();
    batch.position.finishedHostNs = finished.count();
    batch.linkCounters.push_back(toRecord(link.counters(), finished));
    batch.clockEstimates.push_back(toRecord(link.clockEstimate(), finished));
    return batch;
  }

  // Why the samples now start at a different frame after a passing test: the excess of the frame
  // that decided it (the last one now skipped, or the first one kept again).
  std::string settleLeadChange(std::string_view where, int before, int now) const {
    const bool later = now > before;
    const int decisive = later ? now - 1 : now;
    const auto e = settleLead.excessAt(decisive);
    // A skip needs both ratios over their limits, a keep either under: the message gives both.
    const std::string why =
        e ? fmt::format(
                "frame {} after a pass is off its position's final mean by {:.2f} x the noise "
                "variance over {} positions (limit {:.2f}; {:.2f} without the largest offset, "
                "limit {:.2f})",
                decisive, e->ratio, e->positions, later ? e->skipLimit : e->keepLimit, e->ratioWithoutLargest,
                later ? e->skipLimitWithoutLargest : e->keepLimitWithoutLargest)
          : std::string("no position has reached frame ") + std::to_string(decisive);
    return fmt::format("{}: samples now start {} frame(s) after a passing settle test's first (were {}): {}",
                       where, now, before, why);
  }

  // The run's first lead: a run learns from nothing (a resumed one too), so its events alone give
  // each position's.
  std::string settleLeadStart(std::string_view where) const {
    return fmt::format(
        "{}: the run has learnt nothing yet of the frames after a passing settle test: "
        "from the first position that passes, its samples start {} frame(s) after the "
        "test's first",
        where, settleLeadUsed);
  }

  // The median of the recent positions' per-frame noise; absent before the first position.
  std::optional<double> noiseEstimate() const {
    if (recentNoisePx.empty()) return std::nullopt;
    std::vector<double> v(recentNoisePx.begin(), recentNoisePx.end());
    const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
    std::nth_element(v.begin(), mid, v.end());
    return *mid;
  }
  void learnNoise(const std::vector<db::SampleRecord>& samples) {
    if (r.plan_.campaign.settling.mode != SettleMode::Adaptive || samples.size() < 2) return;
    // From the later half only: the first samples may be the test's own frames, or follow them,
    // while a ringing the test let pass still decays; learnt from them, the ringing would raise
    // the noise estimate and so loosen the next positions' test (measured: a 25 % high estimate
    // and a 12 % higher random error than a long fixed settle on the lab preset).
    // A position of 2 or 3 samples has no later half to speak of: all of them.
    const std::size_t from = samples.size() >= 4 ? samples.size() / 2 : 0;
    const db::SampleStats stats = db::summarize(std::span(samples).subspan(from));
    const double noise = std::sqrt(0.5 * (stats.stdXPx * stats.stdXPx + stats.stdYPx * stats.stdYPx));
    if (!(noise > 0.0)) return;
    recentNoisePx.push_back(noise);
    while (static_cast<int>(recentNoisePx.size()) > r.plan_.campaign.settling.adaptive.noisePositions)
      recentNoisePx.pop_front();
  }

  // Measures one position through all its attempts; empty when it was stored.
  std::optional<SessionEnding> runPosition(const PlannedSequence& seq, const PlannedPosition& pos) {
    std::vector<db::EventRecord> events;
    int rejectedTotal = 0;
    int earlyTotal = 0;
    int axisClears = 0;
    for (int attempt = 1;; ++attempt) {
      if (stopRequested()) {
        // At the position boundary: nothing of this position was measured (or it is retried).
        auto d = faults.decide(Fault{Device::Runner, Operation::Move,
                                     Error{Errc::Aborted, fmt::format("stop requested before {} position {}",
                                                                      seq.name, pos.ordinal)}},
                               attempt, axisClears);
        events.push_back(d.record);
        reportFault(d.record, seq.index, pos.ordinal);
        sessionEvents.insert(sessionEvents.end(), events.begin(), events.end());
        return SessionEnding{db::SessionStatus::Interrupted, d.decision.reason};
      }
      auto measured = measure(seq, pos);
      faults.logRejections(sampler.rejections(), seq, pos, attempt, events);
      faults.logLinkEvents(events);
      rejectedTotal += sampler.rejectedCount();
      earlyTotal += sampler.discardedEarly();
      outcome.framesDiscardedEarly += sampler.discardedEarly();
      outcome.framesRejected += sampler.rejectedCount();

      if (measured) {
        db::PositionBatch batch = std::move(*measured);
        batch.position.attempts = attempt;
        // The attempts' events (their rejections, link warnings and fault decisions, the stored
        // attempt's own among them) first, then what the stored attempt's measuring added: a lead
        // change, a capped settle.
        batch.events.insert(batch.events.begin(), std::make_move_iterator(events.begin()),
                            std::make_move_iterator(events.end()));
        const int samples = static_cast<int>(batch.samples.size());
        learnNoise(batch.samples);
        if (batch.settle) {
          if (batch.settle->outcome == db::SettleOutcome::Settled)
            settleLead.learn(sampler.droppedLead(), batch.samples);
          settleLeadStored = settleLeadUsed;
        }
        if (auto w = writer->writePosition(std::move(batch)); !w) {
          auto d = faults.decide(Fault{Device::Store, Operation::Store, w.error()}, attempt, axisClears);
          sessionEvents.push_back(d.record);
          reportFault(d.record, seq.index, pos.ordinal);
          return SessionEnding{db::SessionStatus::Failed, d.decision.reason};
        }
        tracker.positionDone(samples, rejectedTotal, earlyTotal);
        ++outcome.positionsStored;
        outcome.samplesStored += samples;
        r.progress_.positionDone(PositionDone{seq.index, pos.ordinal, pos.role, pos.outerDeg, pos.innerDeg,
                                              samples, rejectedTotal, earlyTotal, attempt,
                                              std::chrono::duration_cast<Seconds>(lastSettle), snapshot(),
                                              lastDecision, settleLeadNote});
        return std::nullopt;
      }

      const Fault& f = measured.error();
      auto d = faults.decide(f, attempt, axisClears);
      events.push_back(d.record);
      reportFault(d.record, seq.index, pos.ordinal);
      if (f.device == Device::Turntable && f.operation == Operation::Move)
        events.push_back(faults.axisTargets());
      switch (d.decision.action) {
        case FaultAction::Retry:
          continue;
        case FaultAction::ClearAxisAndRepeat: {
          ++axisClears;
          if (auto e = faults.clearFaultedAxes(f)) {
            events.push_back(*e);
            reportFault(*e, seq.index, pos.ordinal);
            storeFailed(seq, pos, attempt, std::move(events));
            return SessionEnding{db::SessionStatus::Paused, e->message};
          }
          continue;
        }
        case FaultAction::Pause:
          storeFailed(seq, pos, attempt, std::move(events));
          return SessionEnding{db::SessionStatus::Paused, d.decision.reason};
        case FaultAction::Abort:
          // The position in flight is discarded: its events stay, tied to no position. A stop the
          // operator asked for (a signal) leaves the session interrupted; one the policy decided, aborted.
          sessionEvents.insert(sessionEvents.end(), events.begin(), events.end());
          return SessionEnding{
              f.error.code == Errc::Aborted ? db::SessionStatus::Interrupted : db::SessionStatus::Aborted,
              d.decision.reason};
        case FaultAction::Fail:
          sessionEvents.insert(sessionEvents.end(), events.begin(), events.end());
          return SessionEnding{db::SessionStatus::Failed, d.decision.reason};
      }
    }
  }

  // A paused position is stored as failed (no samples) so its events stay linked to it; a resumed
  // run measures it again and the store updates the row in place.
  void storeFailed(const PlannedSequence& seq, const PlannedPosition& pos, int attempts,
                   std::vector<db::EventRecord> events) {
    db::PositionBatch batch;
    db::PositionRecord& p = batch.position;
    p.sequenceId = sequenceIds.at(seq.index);
    p.ordinal = pos.ordinal;
    p.commandedOuterDeg = pos.outerDeg;
    p.commandedInnerDeg = pos.innerDeg;
    p.startedHostNs = now().count();
    p.finishedHostNs = p.startedHostNs;
    p.status = db::PositionStatus::Failed;
    p.attempts = attempts;
    batch.events = std::move(events);
    if (auto w = writer->writePosition(std::move(batch)); !w) {
      sessionEvents.push_back(event(db::Severity::Error, toString(FaultKind::StoreError), "store",
                                    w.error().describe(), db::EventAction::None));
    }
  }

  // ---- the end -----------------------------------------------------------------------------

  void finish(SessionEnding wanted) {
    const SessionEnding ended =
        end.finish(session, std::move(wanted), std::move(writer), std::move(sessionEvents));
    outcome.status = ended.status;
    outcome.reason = ended.reason;
    outcome.session = session;
    r.progress_.sessionFinished(SessionFinished{session, ended.status, ended.reason, snapshot()});
  }

  // ---- the whole run -----------------------------------------------------------------------

  Result<RunOutcome> execute(bool resumed) {
    outcome.session = session;
    const Plan& plan = r.plan_;

    auto w = db::SessionWriter::open(r.store_.path(), session);
    if (!w) return tl::unexpected(w.error());
    writer = std::move(*w);

    int alreadyDone = 0;
    long long samplesAlreadyDone = 0;
    for (const auto& seq : plan.sequences) {
      for (const auto& pos : seq.positions) {
        if (complete.count(db::PositionKey{seq.index, pos.ordinal}) != 0) {
          ++alreadyDone;
          samplesAlreadyDone += pos.samples;
        }
      }
    }
    outcome.positionsSkipped = alreadyDone;
    tracker.start(nowS(), alreadyDone, samplesAlreadyDone);
    r.progress_.sessionStarted(SessionStarted{session, plan.campaign.name, resumed, alreadyDone,
                                              estimateDuration(plan, r.bench_).total(), snapshot()});

    if (auto s = setUpInstruments(); !s) {
      const int maxAttempts = plan.campaign.validation.maxAttemptsPerPosition;
      // No retry at set-up: whatever failed there needs a look before the campaign goes on.
      auto d = faults.decide(s.error(), maxAttempts, kMaxAxisFaultClearsPerPosition);
      sessionEvents.push_back(d.record);
      reportFault(d.record, -1, -1);
      const auto status = d.decision.action == FaultAction::Abort  ? db::SessionStatus::Aborted
                          : d.decision.action == FaultAction::Fail ? db::SessionStatus::Failed
                                                                   : db::SessionStatus::Paused;
      finish(SessionEnding{status, d.decision.reason});
      return outcome;
    }

    for (const auto& seq : plan.sequences) {
      int seqDone = 0;
      for (const auto& pos : seq.positions)
        seqDone += complete.count(db::PositionKey{seq.index, pos.ordinal}) ? 1 : 0;
      if (seqDone == static_cast<int>(seq.positions.size())) continue;
      r.progress_.sequenceStarted(
          SequenceStarted{seq.index, seq.name, static_cast<int>(seq.positions.size()), seqDone, snapshot()});
      for (const auto& pos : seq.positions) {
        if (complete.count(db::PositionKey{seq.index, pos.ordinal}) != 0) continue;
        if (auto ending = runPosition(seq, pos)) {
          finish(std::move(*ending));
          return outcome;
        }
      }
    }
    finish(SessionEnding{});
    return outcome;
  }
};

CampaignRunner::CampaignRunner(const Plan& plan, const BenchConfig& bench, Instruments instruments,
                               db::Store& store, ProgressSink& progress,
                               const std::atomic<bool>& stopRequested, RunnerOptions options)
    : plan_(plan),
      bench_(bench),
      instruments_(instruments),
      store_(store),
      progress_(progress),
      stop_(stopRequested),
      options_(options) {}

namespace {

Status connectAll(Instruments& in) {
  if (auto s = in.turntable.connect(); !s) return s;
  if (auto s = in.starSimulator.connect(); !s) return s;
  return in.sensor.open();
}

}  // namespace

Result<RunOutcome> CampaignRunner::run(db::SessionInfo info) {
  if (auto s = options_.validate(); !s) return tl::unexpected(s.error());
  if (options_.connectInstruments) {
    if (auto s = connectAll(instruments_); !s) return tl::unexpected(s.error());
  }
  if (info.turntableIdn.empty()) {
    auto idn = instruments_.turntable.identify();
    if (!idn) return tl::unexpected(idn.error());
    info.turntableIdn = *idn;
  }
  if (info.starSimulatorIdn.empty()) {
    auto idn = instruments_.starSimulator.identify();
    if (!idn) return tl::unexpected(idn.error());
    info.starSimulatorIdn = *idn;
  }
  if (info.sensor.model.empty()) {
    info.sensor =
        db::SensorIdentity{bench_.sensor.model, bench_.sensor.serialNumber, bench_.sensor.frameRateHz,
                           static_cast<std::int64_t>(bench_.sensor.exposure.count())};
  }
  if (info.operatorName.empty()) info.operatorName = plan_.campaign.operatorName;
  if (info.notes.empty()) info.notes = plan_.campaign.notes;
  auto session = store_.createSession(info);
  if (!session) return tl::unexpected(session.error());

  Impl impl(*this);
  impl.session = *session;
  for (const auto& seq : plan_.sequences) {
    auto id = store_.addSequence(db::SequenceInfo{*session, seq.index, seq.name, scannedAxisName(seq),
                                                  seq.parametersJson.empty() ? "{}" : seq.parametersJson});
    if (!id) return tl::unexpected(id.error());
    impl.sequenceIds[seq.index] = *id;
  }
  return impl.execute(false);
}

Result<RunOutcome> CampaignRunner::resume(db::SessionId session) {
  if (auto s = options_.validate(); !s) return tl::unexpected(s.error());
  auto record = store_.session(session);
  if (!record) return tl::unexpected(record.error());
  auto stored = store_.sequences(session);
  if (!stored) return tl::unexpected(stored.error());

  Impl impl(*this);
  impl.session = session;
  auto matched = storedSequenceIds(plan_, session, *stored);
  if (!matched) return tl::unexpected(matched.error());
  impl.sequenceIds = std::move(*matched);
  auto done = store_.completedPositions(session);
  if (!done) return tl::unexpected(done.error());
  impl.complete.insert(done->begin(), done->end());

  if (options_.connectInstruments) {
    if (auto s = connectAll(instruments_); !s) return tl::unexpected(s.error());
  }
  for (const auto& seq : plan_.sequences) {
    if (impl.sequenceIds.count(seq.index) != 0) continue;
    auto id = store_.addSequence(db::SequenceInfo{session, seq.index, seq.name, scannedAxisName(seq),
                                                  seq.parametersJson.empty() ? "{}" : seq.parametersJson});
    if (!id) return tl::unexpected(id.error());
    impl.sequenceIds[seq.index] = *id;
  }
  if (auto s = store_.setSessionStatus(session, db::SessionStatus::Running, "resumed"); !s) {
    return tl::unexpected(s.error());
  }
  return impl.execute(true);
}

}  // namespace sb::acq
