#include "acquisition/plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "analysis/random.h"
#include "config_reader.h"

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

// Commanded angles sit on the controller's resolution grid, so the plan says exactly what the
// controller will be told (and repeated expansions compare equal).
// Dividing the whole count by 1e5 (not multiplying by 1e-5) gives the double nearest the decimal
// angle, so -6 stays -6 and 90 stays 90 (a product would land one ulp off and outside a limit).
constexpr double kStepsPerDeg = 100000.0;  // 1 / kTurntableResolutionDeg
double snap(double deg) {
  const double snapped = std::round(deg * kStepsPerDeg) / kStepsPerDeg;
  return snapped == 0.0 ? 0.0 : snapped;  // no -0
}

double approachOffset(Approach approach, double overshootDeg) {
  switch (approach) {
    case Approach::Positive:
      return -overshootDeg;
    case Approach::Negative:
      return overshootDeg;
    case Approach::Direct:
      return 0.0;
  }
  return 0.0;
}

class PlanBuilder {
 public:
  explicit PlanBuilder(const CampaignConfig& campaign) : campaign_(campaign) {}

  void begin(PlannedSequence sequence) { plan_.sequences.push_back(std::move(sequence)); }

  void addMeasurement(int pointIndex, double outerDeg, double innerDeg, std::optional<double> approachOuter,
                      std::optional<double> approachInner, int samples) {
    if (campaign_.reference && measurements_ % campaign_.reference->everyPositions == 0) addReference();
    PlannedPosition p;
    p.role = PositionRole::Measurement;
    p.pointIndex = pointIndex;
    p.outerDeg = snap(outerDeg);
    p.innerDeg = snap(innerDeg);
    if (approachOuter) p.approachOuterDeg = snap(*approachOuter);
    if (approachInner) p.approachInnerDeg = snap(*approachInner);
    p.samples = samples;
    push(std::move(p));
    ++measurements_;
  }

  Plan finish() {
    if (campaign_.reference && !plan_.sequences.empty() && measurements_ > 0) addReference();
    plan_.campaign = campaign_;
    return std::move(plan_);
  }

 private:
  void addReference() {
    const ReferencePosition& ref = *campaign_.reference;
    PlannedPosition p;
    p.role = PositionRole::Reference;
    p.pointIndex = references_++;
    p.outerDeg = snap(ref.outerDeg);
    p.innerDeg = snap(ref.innerDeg);
    p.approachOuterDeg = snap(ref.outerDeg - kReferenceOvershootDeg);
    p.approachInnerDeg = snap(ref.innerDeg - kReferenceOvershootDeg);
    p.samples = ref.samples;
    push(std::move(p));
  }

  void push(PlannedPosition p) {
    auto& positions = plan_.sequences.back().positions;
    p.ordinal = static_cast<int>(positions.size());
    positions.push_back(std::move(p));
  }

  const CampaignConfig& campaign_;
  Plan plan_;
  int measurements_ = 0;
  int references_ = 0;
};

nlohmann::json commonParameters(const Procedure& p) {
  nlohmann::json j;
  j["type"] = std::string(toString(p.type));
  j["name"] = p.name;
  j["samples"] = p.samples;
  j["approach"] = std::string(toString(p.approach));
  j["overshoot_deg"] = p.overshootDeg;
  return j;
}

void expandSCurve(const Procedure& p, int procedureIndex, PlanBuilder& b) {
  const auto& s = p.scurve;
  const bool field = p.type == ProcedureType::SCurveField;
  const std::vector<double> points = field ? s.fieldOuterDeg : std::vector<double>{0.0};
  const double offset = approachOffset(p.approach, p.overshootDeg);
  for (std::size_t f = 0; f < points.size(); ++f) {
    // The field point (outer, inner); for a plain scurve the start and hold are absolute.
    double outerBase = 0.0;
    double innerBase = 0.0;
    if (field) {
      outerBase = points[f];
      innerBase = s.fieldInnerDeg;
      (s.axis == devices::Axis::Outer ? outerBase : innerBase) += s.startDeg;
    } else {
      outerBase = s.axis == devices::Axis::Outer ? s.startDeg : s.holdDeg;
      innerBase = s.axis == devices::Axis::Inner ? s.startDeg : s.holdDeg;
    }
    PlannedSequence seq;
    seq.index = 0;
    seq.procedureIndex = procedureIndex;
    seq.name = field ? fmt::format("{}@{}deg", p.name, formatNumber(points[f])) : p.name;
    seq.type = p.type;
    seq.scannedAxis = s.axis;
    nlohmann::json j = commonParameters(p);
    if (!p.analyse) j["analyse"] = false;
    j["axis"] = devices::axisName(s.axis);
    j["start_deg"] = s.axis == devices::Axis::Outer ? outerBase : innerBase;
    j["step_deg"] = s.stepDeg;
    j["count"] = s.count;
    j["hold_deg"] = s.axis == devices::Axis::Outer ? innerBase : outerBase;
    if (field) {
      j["field_index"] = f;
      j["field_outer_deg"] = points[f];
      j["field_inner_deg"] = s.fieldInnerDeg;
      j["start_offset_deg"] = s.startDeg;
    }
    seq.parametersJson = j.dump();
    b.begin(std::move(seq));
    for (int i = 0; i < s.count; ++i) {
      const double d = s.stepDeg * i;  // from the start, not accumulated: no drift of rounding
      const bool outerScanned = s.axis == devices::Axis::Outer;
      const double outer = outerScanned ? outerBase + d : outerBase;
      const double inner = outerScanned ? innerBase : innerBase + d;
      std::optional<double> ao;
      std::optional<double> ai;
      if (p.approach != Approach::Direct) {
        (outerScanned ? ao : ai) = (outerScanned ? outer : inner) + offset;
      }
      b.addMeasurement(i, outer, inner, ao, ai, p.samples);
    }
  }
}

// Rectangle procedures approach on both axes.
std::pair<std::optional<double>, std::optional<double>> rectangleApproach(const Procedure& p, double outer,
                                                                          double inner) {
  if (p.approach == Approach::Direct) return {std::nullopt, std::nullopt};
  const double offset = approachOffset(p.approach, p.overshootDeg);
  return {outer + offset, inner + offset};
}

void expandRandom(const Procedure& p, int procedureIndex, PlanBuilder& b) {
  const auto& s = p.random;
  PlannedSequence seq;
  seq.procedureIndex = procedureIndex;
  seq.name = p.name;
  seq.type = p.type;
  nlohmann::json j = commonParameters(p);
  j["count"] = s.count;
  j["seed"] = s.seed;
  j["outer_min_deg"] = s.outer.minDeg;
  j["outer_max_deg"] = s.outer.maxDeg;
  j["inner_min_deg"] = s.inner.minDeg;
  j["inner_max_deg"] = s.inner.maxDeg;
  seq.parametersJson = j.dump();
  b.begin(std::move(seq));
  analysis::Random rng(s.seed);
  // Snapping to the resolution must not step outside the rectangle.
  const auto inside = [](double deg, const devices::AxisLimits& span) {
    double v = snap(deg);
    if (v > span.maxDeg) v = snap(v - kTurntableResolutionDeg);
    if (v < span.minDeg) v = snap(v + kTurntableResolutionDeg);
    return v;
  };
  for (int i = 0; i < s.count; ++i) {
    const double outer = inside(rng.uniform(s.outer.minDeg, s.outer.maxDeg), s.outer);
    const double inner = inside(rng.uniform(s.inner.minDeg, s.inner.maxDeg), s.inner);
    const auto [ao, ai] = rectangleApproach(p, outer, inner);
    b.addMeasurement(i, outer, inner, ao, ai, p.samples);
  }
}

void expandGrid(const Procedure& p, int procedureIndex, PlanBuilder& b) {
  const auto& g = p.grid;
  const int nOuter = static_cast<int>(std::lround((g.outer.maxDeg - g.outer.minDeg) / g.outerStepDeg)) + 1;
  const int nInner = static_cast<int>(std::lround((g.inner.maxDeg - g.inner.minDeg) / g.innerStepDeg)) + 1;
  PlannedSequence seq;
  seq.procedureIndex = procedureIndex;
  seq.name = p.name;
  seq.type = p.type;
  nlohmann::json j = commonParameters(p);
  j["outer_min_deg"] = g.outer.minDeg;
  j["outer_max_deg"] = g.outer.maxDeg;
  j["outer_step_deg"] = g.outerStepDeg;
  j["inner_min_deg"] = g.inner.minDeg;
  j["inner_max_deg"] = g.inner.maxDeg;
  j["inner_step_deg"] = g.innerStepDeg;
  j["order"] = "outer-major";
  seq.parametersJson = j.dump();
  b.begin(std::move(seq));
  // Outer-major raster: the inner frame (the lighter one) makes the frequent short moves.
  int index = 0;
  for (int io = 0; io < nOuter; ++io) {
    for (int ii = 0; ii < nInner; ++ii) {
      const double outer = g.outer.minDeg + g.outerStepDeg * io;
      const double inner = g.inner.minDeg + g.innerStepDeg * ii;
      const auto [ao, ai] = rectangleApproach(p, outer, inner);
      b.addMeasurement(index++, outer, inner, ao, ai, p.samples);
    }
  }
}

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

}  // namespace

Result<Plan> expandPlan(const CampaignConfig& campaign, const BenchConfig& bench) {
  if (campaign.procedures.empty()) return fail(Errc::Config, "plan: the campaign has no procedure");
  PlanBuilder builder(campaign);
  for (std::size_t i = 0; i < campaign.procedures.size(); ++i) {
    const Procedure& p = campaign.procedures[i];
    const int index = static_cast<int>(i);
    switch (p.type) {
      case ProcedureType::SCurve:
      case ProcedureType::SCurveField:
        expandSCurve(p, index, builder);
        break;
      case ProcedureType::RandomPositions:
        expandRandom(p, index, builder);
        break;
      case ProcedureType::Grid:
        expandGrid(p, index, builder);
        break;
    }
  }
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
  return plan;
}

DurationEstimate estimateDuration(const Plan& plan, const BenchConfig& bench) {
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
  const int extraFrames = plan.campaign.settling.discardEarlyExposures ? 1 : 0;
  // Until the first move the side the turntable last came from is unknown: approach anyway.
  bool first = true;
  for (const auto& seq : plan.sequences) {
    for (const auto& pos : seq.positions) {
      const bool detourOuter =
          pos.approachOuterDeg && (first || approachNeeded(outerAt, pos.outerDeg, *pos.approachOuterDeg));
      const bool detourInner =
          pos.approachInnerDeg && (first || approachNeeded(innerAt, pos.innerDeg, *pos.approachInnerDeg));
      first = false;
      if (detourOuter || detourInner) {
        leg(detourOuter ? *pos.approachOuterDeg : outerAt, detourInner ? *pos.approachInnerDeg : innerAt);
      }
      leg(pos.outerDeg, pos.innerDeg);
      e.settling += Seconds{plan.campaign.settling.extraSettle};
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
  out += fmt::format("Settling: +{} ms after in position, {}wait for a stable star (timeout {} ms), {}\n",
                     c.settling.extraSettle.count(), c.settling.waitStarStable ? "" : "no ",
                     c.settling.starStableTimeout.count(),
                     c.settling.discardEarlyExposures ? "early exposures discarded" : "early exposures kept");
  out += fmt::format("Validation: {}{}{}at most {} frames and {} attempts per position\n",
                     c.validation.requireSingleStar ? "exactly one star, " : "",
                     c.validation.rejectSaturated ? "no saturated pixel, " : "",
                     c.validation.rejectFlagged ? "no flagged star, " : "", c.validation.maxFramesPerPosition,
                     c.validation.maxAttemptsPerPosition);
  out += "Procedures:\n";
  for (std::size_t i = 0; i < c.procedures.size(); ++i) {
    const Procedure& p = c.procedures[i];
    out += fmt::format("  {}. {} \"{}\": ", i + 1, toString(p.type), p.name);
    switch (p.type) {
      case ProcedureType::SCurve:
        out += fmt::format("{} from {} deg by {} deg x {} positions, {} held at {} deg",
                           devices::axisName(p.scurve.axis), formatNumber(p.scurve.startDeg),
                           formatNumber(p.scurve.stepDeg), p.scurve.count,
                           devices::axisName(p.scurve.axis == devices::Axis::Outer ? devices::Axis::Inner
                                                                                   : devices::Axis::Outer),
                           formatNumber(p.scurve.holdDeg));
        break;
      case ProcedureType::SCurveField: {
        std::string fields;
        for (const double f : p.scurve.fieldOuterDeg)
          fields += (fields.empty() ? "" : ", ") + formatNumber(f);
        out += fmt::format(
            "{} scans of {} from the field point + {} deg by {} deg x {} positions, field points "
            "outer = [{}] deg, inner {} deg",
            p.scurve.fieldOuterDeg.size(), devices::axisName(p.scurve.axis), formatNumber(p.scurve.startDeg),
            formatNumber(p.scurve.stepDeg), p.scurve.count, fields, formatNumber(p.scurve.fieldInnerDeg));
        break;
      }
      case ProcedureType::RandomPositions:
        out += fmt::format("{} positions, seed {}, outer {} .. {} deg, inner {} .. {} deg", p.random.count,
                           p.random.seed, formatNumber(p.random.outer.minDeg),
                           formatNumber(p.random.outer.maxDeg), formatNumber(p.random.inner.minDeg),
                           formatNumber(p.random.inner.maxDeg));
        break;
      case ProcedureType::Grid:
        out += fmt::format("outer {} .. {} deg every {} deg, inner {} .. {} deg every {} deg",
                           formatNumber(p.grid.outer.minDeg), formatNumber(p.grid.outer.maxDeg),
                           formatNumber(p.grid.outerStepDeg), formatNumber(p.grid.inner.minDeg),
                           formatNumber(p.grid.inner.maxDeg), formatNumber(p.grid.innerStepDeg));
        break;
    }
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
  const DurationEstimate e = estimateDuration(plan, bench);
  out += fmt::format("Totals: {} sequences, {} positions ({} measurement + {} reference), {} samples\n",
                     plan.sequences.size(), plan.positionCount(), plan.measurementCount(),
                     plan.referenceCount(), plan.sampleCount());
  out += fmt::format(
      "Estimated duration: {} (moving {}, dwell {}, settling {}, sampling {}, star simulator {}; {} moves)\n",
      formatDuration(e.total()), formatDuration(e.moving), formatDuration(e.dwell),
      formatDuration(e.settling), formatDuration(e.sampling), formatDuration(e.starSimulator), e.moves);
  return out;
}

}  // namespace sb::acq
