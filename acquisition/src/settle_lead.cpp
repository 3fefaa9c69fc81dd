#include "acquisition/settle_lead.h"

#include <algorithm>
#include <cmath>

namespace sb::acq {

double fRatioLimit(int numeratorDof, double denominatorDof, double z) {
  if (numeratorDof <= 0 || !(denominatorDof > 0.0)) return HUGE_VAL;
  // The upper root for an upper quantile (z >= 0), the lower one below the median.
  const double sign = z < 0.0 ? -1.0 : 1.0;
  // (b u - a) / sqrt(c2 u^2 + c1) is nearly a unit normal for u = F^(1/3): solved for u at z.
  const double c1 = 2.0 / (9.0 * static_cast<double>(numeratorDof));
  const double c2 = 2.0 / (9.0 * denominatorDof);
  const double a = 1.0 - c1;
  const double b = 1.0 - c2;
  const double leading = b * b - z * z * c2;
  const double discriminant = z * z * (a * a * c2 + b * b * c1 - z * z * c1 * c2);
  if (!(leading > 0.0) || discriminant < 0.0) return HUGE_VAL;
  const double u = (a * b + sign * std::sqrt(discriminant)) / leading;
  return u * u * u;
}

namespace {

// The z of each of two independent statistics whose larger one stays under its limit with the
// probability a single one has at `z`: Phi(z') = sqrt(Phi(z)). By bisection: a few dozen steps.
double zOfTheLargerOfTwo(double z) {
  const auto phi = [](double x) { return 0.5 * std::erfc(-x / std::sqrt(2.0)); };
  const double target = std::sqrt(phi(z));
  double lo = z, hi = z + 4.0;
  for (int i = 0; i < 60; ++i) {
    const double mid = 0.5 * (lo + hi);
    (phi(mid) < target ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

SettleLeadLearner::SettleLeadLearner(SettleLeadSettings settings) : settings_(settings) {
  settings_.indices = std::max(settings_.indices, 0);
  settings_.memory = std::max(settings_.memory, 1);
  settings_.minimum = std::max(settings_.minimum, 0);
  lead_ = settings_.minimum;
  // Both axes are judged and the larger ratio decides: each axis at the z that keeps the pair's
  // probabilities those of one statistic at the settings' z.
  skipAxisZ_ = zOfTheLargerOfTwo(settings_.skipZ);
  keepAxisZ_ = zOfTheLargerOfTwo(settings_.keepZ);
}

void SettleLeadLearner::learn(std::span<const db::SampleRecord> dropped,
                              std::span<const db::SampleRecord> kept) {
  if (kept.size() < kMinimumSamples) return;
  // The later half is the reference, as for the noise the test judges against; the frames judged
  // are the ones before it, so that no frame is compared with a mean it is part of.
  const std::size_t laterCount = kept.size() / 2;
  const auto later = kept.subspan(kept.size() - laterCount);
  const auto value = [](const db::SampleRecord& s, int axis) { return axis == 0 ? s.xPx : s.yPx; };
  const std::size_t judged =
      std::min(static_cast<std::size_t>(settings_.indices), dropped.size() + kept.size() - laterCount);
  const auto frameAt = [&](std::size_t j) -> const db::SampleRecord& {
    return j < dropped.size() ? dropped[j] : kept[j - dropped.size()];
  };
  const auto finite = [](const db::SampleRecord& s) { return std::isfinite(s.xPx) && std::isfinite(s.yPx); };
  if (!std::all_of(later.begin(), later.end(), finite)) return;
  for (std::size_t j = 0; j < judged; ++j)
    if (!finite(frameAt(j))) return;
  Offsets o;
  o.referenceDof = static_cast<int>(laterCount) - 1;
  const db::SampleStats reference = db::summarize(later);
  const std::array<double, 2> mean{reference.meanXPx, reference.meanYPx};
  const std::array<double, 2> spread{reference.stdXPx, reference.stdYPx};
  for (int axis = 0; axis < 2; ++axis) {
    // A frame independent of the later half is off its mean by the noise and the mean's own error.
    o.noiseVariance[axis] = spread[axis] * spread[axis] * (1.0 + 1.0 / static_cast<double>(laterCount));
  }
  if (!(o.noiseVariance[0] > 0.0) || !(o.noiseVariance[1] > 0.0)) return;
  o.squared.resize(judged);
  for (std::size_t j = 0; j < judged; ++j) {
    for (int axis = 0; axis < 2; ++axis) {
      const double d = value(frameAt(j), axis) - mean[axis];
      o.squared[j][axis] = d * d;
    }
  }
  recent_.push_back(std::move(o));
  while (recent_.size() > static_cast<std::size_t>(settings_.memory)) recent_.pop_front();
  pool();
  decide();
}

void SettleLeadLearner::pool() {
  // Recomputed rather than kept as running sums: a few hundred positions of a dozen indices, and
  // no rounding left behind by the positions that leave the memory.
  pooled_.assign(static_cast<std::size_t>(settings_.indices), Pooled{});
  for (const Offsets& o : recent_) {
    for (std::size_t j = 0; j < o.squared.size(); ++j) {
      Pooled& p = pooled_[j];
      ++p.positions;
      p.referenceDof += o.referenceDof;
      for (int axis = 0; axis < 2; ++axis) {
        p.squared[axis] += o.squared[j][axis];
        p.noise[axis] += o.noiseVariance[axis];
        // Largest against its own position's noise: on a chip whose noise changes along the scan
        // the wild frame of a quiet position is the one to leave out, not a noisy position's.
        const double normalized = o.squared[j][axis] / o.noiseVariance[axis];
        if (normalized > p.largestNormalized[axis]) {
          p.largestNormalized[axis] = normalized;
          p.largestSquared[axis] = o.squared[j][axis];
          p.largestNoise[axis] = o.noiseVariance[axis];
          p.largestDof[axis] = o.referenceDof;
        }
      }
    }
  }
}

std::optional<LeadExcess> SettleLeadLearner::excessAt(int index) const {
  if (index < 0 || index >= static_cast<int>(pooled_.size())) return std::nullopt;
  const Pooled& p = pooled_[static_cast<std::size_t>(index)];
  if (p.positions == 0) return std::nullopt;
  LeadExcess e;
  e.index = index;
  e.positions = p.positions;
  const auto ratioOf = [&](int axis) { return p.squared[axis] / p.noise[axis]; };
  e.ratio = std::max(ratioOf(0), ratioOf(1));
  e.skipLimit = fRatioLimit(p.positions, p.referenceDof, skipAxisZ_);
  e.keepLimit = fRatioLimit(p.positions, p.referenceDof, keepAxisZ_);
  // Without the largest offset, on either axis: the larger of the two again decides, against the
  // limits of its axis's positions less the one left out.
  int withoutAxis = 0;
  double without = 0.0;
  for (int axis = 0; axis < 2; ++axis) {
    const double noise = p.noise[axis] - p.largestNoise[axis];
    const double r = noise > 0.0 ? (p.squared[axis] - p.largestSquared[axis]) / noise : 0.0;
    if (r > without) {
      without = r;
      withoutAxis = axis;
    }
  }
  const double dofWithout = p.referenceDof - p.largestDof[withoutAxis];
  e.ratioWithoutLargest = without;
  e.skipLimitWithoutLargest = fRatioLimit(p.positions - 1, dofWithout, skipAxisZ_);
  e.keepLimitWithoutLargest = fRatioLimit(p.positions - 1, dofWithout, keepAxisZ_);
  return e;
}

void SettleLeadLearner::decide() {
  if (positions() < kMinimumPositions) return;
  // Ringing decays: the frames that carry it lead. Kept again from the last skipped one back,
  // skipped from the first kept one on.
  const auto judged = [](const std::optional<LeadExcess>& e) {
    return e && e->positions >= kMinimumPositions;
  };
  while (lead_ > settings_.minimum) {
    const auto e = excessAt(lead_ - 1);
    if (!judged(e) || !e->keeps()) break;
    --lead_;
  }
  while (lead_ < settings_.indices) {
    const auto e = excessAt(lead_);
    if (!judged(e) || !e->skips()) break;
    ++lead_;
  }
}

}  // namespace sb::acq
