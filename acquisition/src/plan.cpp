#include "acquisition/plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "acquisition/plan_optics.h"
#include "config_reader.h"
#include "plan_builder.h"

namespace sb::acq {

using detail::formatNumber;
using Seconds = std::chrono::duration<double>;

int PlannedSequence::measurementCount() const {
  return static_cast<int>(std::count_if(positions.begin(), positions.end(), [](const PlannedPosition& p) {
    return p.role == PositionRole::Measurement;
  }));
}

int PlannedSequence::referenceCount() const {
  return static_cast<int>(positions.size()) - measurementCount();
}

int Plan::positionCount() const {
  int n = 0;
  for (const auto& s : sequences) n += static_cast<int>(s.positions.size());
  return n;
}

int Plan::measurementCount() const {
  int n = 0;
  for (const auto& s : sequences) n += s.measurementCount();
  return n;
}

int Plan::referenceCount() const {
  return positionCount() - measurementCount();
}

long long Plan::sampleCount() const {
  long long n = 0;
  for (const auto& s : sequences) {
    for (const auto& p : s.positions) n += p.samples;
  }
  return n;
}

bool approachNeeded(double fromDeg, double targetDeg, double approachDeg) {
  if (fromDeg == targetDeg) return false;
  // Same sign: the straight move already travels the way the approach would.
  return (targetDeg - approachDeg) * (targetDeg - fromDeg) <= 0.0;
}

Seconds trapezoidMoveTime(double distanceDeg, const devices::MotionProfile& profile) {
  const double d = std::fabs(distanceDeg);
  if (d == 0.0) return Seconds{0.0};
  const double v = profile.rateDegPerS;
  const double a = profile.accelDegPerS2;
  // Reaching the rate takes v/a and covers v^2/(2a) each way; shorter moves never reach it.
  if (d >= v * v / a) return Seconds{d / v + v / a};
  return Seconds{2.0 * std::sqrt(d / a)};
}

std::string formatDuration(Seconds duration) {
  const double s = duration.count();
  if (s < 60.0) return fmt::format("{:.1f} s", s);
  const auto total = static_cast<long long>(std::llround(s));
  const long long h = total / 3600;
  const long long m = (total % 3600) / 60;
  const long long sec = total % 60;
  if (h > 0) return fmt::format("{} h {:02d} min {:02d} s", h, m, sec);
  return fmt::format("{} min {:02d} s", m, sec);
}

namespace {

Status checkInside(const BenchConfig& bench, const PlannedSequence& seq, const PlannedPosition& pos,
                   devices::Axis axis, double deg, const char* what) {
  const auto& limits = bench.turntable.axis(axis).limits;
  if (limits.contains(deg)) return {};
  return fail(
      Errc::Config,
      fmt::format("plan: sequence \"{}\" position {}: {} {} angle {} deg is outside the limits {} .. {} deg",
                  seq.name, pos.ordinal, what, devices::axisName(axis), formatNumber(deg),
                  formatNumber(limits.minDeg), formatNumber(limits.maxDeg)));
}

// The campaign's procedures, in order, written into the builder.
void expandProcedures(const CampaignConfig& campaign, PlanBuilder& builder) {
  for (std::size_t i = 0; i < campaign.procedures.size(); ++i) {
    const Procedure& p = campaign.procedures[i];
    builder.startProcedure(static_cast<int>(i), p, p.kind(), p.analysis());
    std::visit([&](const auto& spec) { spec.expand(p, builder); }, p.spec);
  }
}

}  // namespace

Result<Plan> expandPlan(const CampaignConfig& campaign, const BenchConfig& bench) {
  if (campaign.procedures.empty()) return fail(Errc::Config, "plan: the campaign has no procedure");
  PlanBuilder builder(campaign);
  expandProcedures(campaign, builder);
  Plan plan = builder.finish();
  // The campaign parser checked the extremes; this re-check covers every angle actually planned
  // (a hand-built CampaignConfig never went through the parser).
  for (std::size_t s = 0; s < plan.sequences.size(); ++s) {
    auto& seq = plan.sequences[s];
    seq.index = static_cast<int>(s);
    if (seq.positions.empty())
      return fail(Errc::Config, fmt::format("plan: sequence \"{}\" has no position", seq.name));
    for (const auto& pos : seq.positions) {
      if (pos.samples < 1) {
        return fail(Errc::Config, fmt::format("plan: sequence \"{}\" position {}: samples must be >= 1",
                                              seq.name, pos.ordinal));
      }
      const auto checks = {
          checkInside(bench, seq, pos, devices::Axis::Outer, pos.outerDeg, "target"),
          checkInside(bench, seq, pos, devices::Axis::Inner, pos.innerDeg, "target"),
          pos.approachOuterDeg
              ? checkInside(bench, seq, pos, devices::Axis::Outer, *pos.approachOuterDeg, "approach")
              : Status{},
          pos.approachInnerDeg
              ? checkInside(bench, seq, pos, devices::Axis::Inner, *pos.approachInnerDeg, "approach")
              : Status{},
      };
      for (const auto& c : checks) {
        if (!c) return tl::unexpected(c.error());
      }
    }
  }
  // A star the plan puts off the detector would only pause the run at that position.
  if (auto s = checkPlanOptics(plan, bench); !s) return tl::unexpected(s.error());
  return plan;
}

Status forEachPlannedSequence(const CampaignConfig& campaign,
                              const std::function<void(const PlannedSequence&)>& visit) {
  if (campaign.procedures.empty()) return fail(Errc::Config, "plan: the campaign has no procedure");
  PlanBuilder builder(campaign, visit);
  expandProcedures(campaign, builder);
  builder.finish();
  return {};
}

DurationEstimate estimateDuration(const Plan& plan, const BenchConfig& bench) {
  return estimateDuration(plan, bench, plan.campaign.settling);
}

DurationEstimate estimateDuration(const Plan& plan, const BenchConfig& bench,
                                  const SettlingPolicy& settling) {
  DurationEstimate e;
  const auto& outerProfile = bench.turntable.outer.profile;
  const auto& innerProfile = bench.turntable.inner.profile;
  double outerAt = 0.0;
  double innerAt = 0.0;
  // One leg: both axes start together; the move is done when the slower one has dwelt in position.
  const auto leg = [&](double outerTo, double innerTo) {
    const double dOuter = outerTo - outerAt;
    const double dInner = innerTo - innerAt;
    if (dOuter == 0.0 && dInner == 0.0) return;
    Seconds motion{0.0};
    Seconds dwell{0.0};
    if (dOuter != 0.0) {
      motion = std::max(motion, trapezoidMoveTime(dOuter, outerProfile));
      dwell = std::max(dwell, Seconds{outerProfile.dwell});
    }
    if (dInner != 0.0) {
      motion = std::max(motion, trapezoidMoveTime(dInner, innerProfile));
      dwell = std::max(dwell, Seconds{innerProfile.dwell});
    }
    e.moving += motion;
    e.dwell += dwell;
    ++e.moves;
    outerAt = outerTo;
    innerAt = innerTo;
  };

  // Lamp on with the campaign's magnitude and band, once.
  e.starSimulator = Seconds{bench.starSimulator.sim.settle};
  const Seconds period = bench.sensor.framePeriod();
  const int extraFrames = settling.discardEarlyExposures ? 1 : 0;
  const bool adaptive = settling.mode == SettleMode::Adaptive;
  const int testFrames = 2 * settling.adaptive.windowFrames;
  // Until the first move the side the turntable last came from is unknown: approach anyway.
  bool first = true;
  for (const auto& seq : plan.sequences) {
    for (const auto& pos : seq.positions) {
      const bool detourOuter =
          pos.approachOuterDeg && (first || approachNeeded(outerAt, pos.outerDeg, *pos.approachOuterDeg));
      const bool detourInner =
          pos.approachInnerDeg && (first || approachNeeded(innerAt, pos.innerDeg, *pos.approachInnerDeg));
      const bool firstPosition = first;
      first = false;
      if (detourOuter || detourInner) {
        leg(detourOuter ? *pos.approachOuterDeg : outerAt, detourInner ? *pos.approachInnerDeg : innerAt);
      }
      leg(pos.outerDeg, pos.innerDeg);
      if (!adaptive) {
        e.settling += Seconds{settling.extraSettle};
      } else if (firstPosition) {
        e.settling += Seconds{settling.adaptive.maxSettle};
      } else {
        e.settling += period * std::max(0, testFrames - (settling.adaptive.keepTestFrames ? pos.samples : 0));
      }
      e.sampling += period * (pos.samples + extraFrames);
    }
  }
  return e;
}

std::vector<std::string> planWarnings(const Plan& plan, const BenchConfig& bench) {
  std::vector<std::string> out;
  const Seconds total = estimateDuration(plan, bench).total();
  if (total > kLongPlanWarning) {
    out.push_back(
        fmt::format("the plan is estimated to take {} ({:.1f} days), more than {} days: check the "
                    "procedures' count and samples and the settling times",
                    formatDuration(total), total.count() / 86400.0, kLongPlanWarning.count() / 24));
  }
  return out;
}

std::string describePlan(const Plan& plan, const BenchConfig& bench) {
  const CampaignConfig& c = plan.campaign;
  std::string out;
  out += fmt::format("Campaign \"{}\"", c.name);
  if (!c.operatorName.empty()) out += fmt::format(", operator {}", c.operatorName);
  out += '\n';
  if (!c.notes.empty()) out += fmt::format("  notes: {}\n", c.notes);
  out += fmt::format(
      "Bench \"{}\": turntable {}, star simulator {}, sensor {} ({} {}, {} Hz, exposure {} ms), {} clock\n",
      bench.name, toString(bench.turntable.link.kind), toString(bench.starSimulator.link.kind),
      toString(bench.sensor.link.kind), bench.sensor.model, bench.sensor.serialNumber,
      formatNumber(bench.sensor.frameRateHz),
      formatNumber(static_cast<double>(bench.sensor.exposure.count()) / 1000.0), toString(bench.clock));
  out += fmt::format("Star: magnitude {:.2f}, band {}..{} nm; lamp {} at the end\n", c.starMagnitude,
                     c.band.loNm, c.band.hiNm, toString(c.finalLamp));
  const std::string settleRule =
      c.settling.mode == SettleMode::Fixed
          ? fmt::format("fixed, +{} ms after in position", c.settling.extraSettle.count())
          : fmt::format(
                "adaptive, sampled once the last 2 x {} frames agree (drift <= {} x noise, "
                "variance <= {} x), at most {} ms after in position",
                c.settling.adaptive.windowFrames, formatNumber(c.settling.adaptive.driftFraction),
                formatNumber(c.settling.adaptive.maxVarianceRatio), c.settling.adaptive.maxSettle.count());
  out += fmt::format("Settling: {}, {}wait for a stable star (timeout {} ms), {}\n", settleRule,
                     c.settling.waitStarStable ? "" : "no ", c.settling.starStableTimeout.count(),
                     c.settling.discardEarlyExposures ? "early exposures discarded" : "early exposures kept");
  out += fmt::format("Validation: {}{}{}at most {} frames and {} attempts per position\n",
                     c.validation.requireSingleStar ? "exactly one star, " : "",
                     c.validation.rejectSaturated ? "no saturated pixel, " : "",
                     c.validation.rejectFlagged ? "no flagged star, " : "", c.validation.maxFramesPerPosition,
                     c.validation.maxAttemptsPerPosition);
  out += "Procedures:\n";
  for (std::size_t i = 0; i < c.procedures.size(); ++i) {
    const Procedure& p = c.procedures[i];
    out += fmt::format("  {}. {} \"{}\": ", i + 1, p.kind(), p.name);
    out += std::visit([](const auto& spec) { return spec.describe(); }, p.spec);
    out += fmt::format(", {} samples each", p.samples);
    if (p.approach != Approach::Direct) {
      out +=
          fmt::format(", approach {} (overshoot {} deg)", toString(p.approach), formatNumber(p.overshootDeg));
    }
    out += '\n';
  }
  out += "Sequences:\n";
  for (const auto& seq : plan.sequences) {
    out += fmt::format("  [{}] {}: {} positions", seq.index, seq.name, seq.measurementCount());
    if (seq.referenceCount() > 0) out += fmt::format(" + {} reference", seq.referenceCount());
    out += '\n';
  }
  if (c.reference) {
    out += fmt::format("Reference: outer {} deg, inner {} deg, every {} positions, {} samples: {} revisits\n",
                       formatNumber(c.reference->outerDeg), formatNumber(c.reference->innerDeg),
                       c.reference->everyPositions, c.reference->samples, plan.referenceCount());
  }
  out += describeFieldCoverage(plan, bench);
  const DurationEstimate e = estimateDuration(plan, bench);
  out += fmt::format("Totals: {} sequences, {} positions ({} measurement + {} reference), {} samples\n",
                     plan.sequences.size(), plan.positionCount(), plan.measurementCount(),
                     plan.referenceCount(), plan.sampleCount());
  out += fmt::format(
      "Estimated duration: {} (moving {}, dwell {}, settling {}, sampling {}, star simulator {}; {} moves)\n",
      formatDuration(e.total()), formatDuration(e.moving), formatDuration(e.dwell),
      formatDuration(e.settling), formatDuration(e.sampling), formatDuration(e.starSimulator), e.moves);
  // Both modes, so that a lab sees what switching would change before it does.
  SettlingPolicy fixed = c.settling;
  fixed.mode = SettleMode::Fixed;
  SettlingPolicy adaptive = c.settling;
  adaptive.mode = SettleMode::Adaptive;
  SettlingPolicy capped = fixed;  // every position waiting the cap: the adaptive mode's worst case
  capped.extraSettle = adaptive.adaptive.maxSettle;
  out += fmt::format(
      "Settling modes: fixed (+{} ms) {}; adaptive {} if every position settles within its test frames, "
      "{} if every one waits the {} ms cap\n",
      fixed.extraSettle.count(), formatDuration(estimateDuration(plan, bench, fixed).total()),
      formatDuration(estimateDuration(plan, bench, adaptive).total()),
      formatDuration(estimateDuration(plan, bench, capped).total()), adaptive.adaptive.maxSettle.count());
  return out;
}

}  // namespace sb::acq
