#include "analysis/random.h"

#include <boost/random/normal_distribution.hpp>
#include <cmath>

namespace sb::analysis {

namespace {

constexpr std::uint64_t rotl(std::uint64_t x, int k) noexcept {
  return (x << k) | (x >> (64 - k));
}

constexpr double kTwoPow53Inv = 1.0 / 9007199254740992.0;

}  // namespace

std::uint64_t splitmix64(std::uint64_t& state) noexcept {
  state += 0x9E3779B97F4A7C15ull;
  std::uint64_t z = state;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

Random::Random(std::uint64_t seed) noexcept {
  std::uint64_t sm = seed;
  for (auto& word : s_) word = splitmix64(sm);
}

Random Random::split(std::uint64_t stream) const noexcept {
  // Mix every word of the parent's state with the stream number, so neighbouring stream numbers
  // and neighbouring parents give unrelated children.
  std::uint64_t sm = stream ^ 0xD1B54A32D192ED03ull;
  std::uint64_t key = splitmix64(sm);
  for (auto word : s_) {
    std::uint64_t mixed = word ^ key;
    key = splitmix64(mixed);
  }
  Random child;
  std::uint64_t seedState = key;
  for (auto& word : child.s_) word = splitmix64(seedState);
  return child;
}

std::uint64_t Random::nextU64() noexcept {
  const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
  const std::uint64_t t = s_[1] << 17;
  s_[2] ^= s_[0];
  s_[3] ^= s_[1];
  s_[1] ^= s_[2];
  s_[0] ^= s_[3];
  s_[2] ^= t;
  s_[3] = rotl(s_[3], 45);
  return result;
}

double Random::uniform() noexcept {
  return static_cast<double>(nextU64() >> 11) * kTwoPow53Inv;
}

double Random::uniform(double lo, double hi) noexcept {
  return lo + (hi - lo) * uniform();
}

double Random::normal() noexcept {
  // Mean 0 and std 1 make the distribution's own affine step exact: the ziggurat's variate as is.
  return boost::random::normal_distribution<double>()(*this);
}

double Random::normal(double mean, double stdDev) noexcept {
  return mean + stdDev * normal();
}

PoissonMean::PoissonMean(double mean) noexcept {
  if (!(mean > 0.0)) return;     // also catches NaN: no light, no draw
  if (mean > 1e15) mean = 1e15;  // also catches +inf; far beyond any full well
  mean_ = mean;
  if (mean < 10.0) {
    expMinus_ = std::exp(-mean);  // exp(-10) is far from underflow
    return;
  }
  const double sqrtMean = std::sqrt(mean);
  logMean_ = std::log(mean);
  b_ = 0.931 + 2.53 * sqrtMean;
  a_ = -0.059 + 0.02483 * b_;
  logInvAlpha_ = std::log(1.1239 + 1.1328 / (b_ - 3.4));
  vr_ = 0.9277 - 3.6224 / (b_ - 2.0);
}

std::uint64_t Random::poisson(double mean) noexcept {
  return poisson(PoissonMean(mean));
}

std::uint64_t Random::poisson(const PoissonMean& mean) noexcept {
  if (mean.mean_ == 0.0) return 0;
  return mean.mean_ < 10.0 ? poissonSmall(mean) : poissonPtrs(mean);
}

std::uint64_t Random::poissonSmall(const PoissonMean& mean) noexcept {
  // Inversion by sequential search: exact, one uniform per draw.
  double u = uniform();
  std::uint64_t k = 0;
  double p = mean.expMinus_;
  double cumulative = p;
  // The bound guards only against a u that rounding leaves above the summed probabilities.
  while (u > cumulative && k < 1000) {
    ++k;
    p *= mean.mean_ / static_cast<double>(k);
    cumulative += p;
  }
  return k;
}

std::uint64_t Random::poissonPtrs(const PoissonMean& mean) noexcept {
  const double a = mean.a_, b = mean.b_, vr = mean.vr_;
  for (;;) {
    const double u = uniform() - 0.5;
    const double v = uniform();
    const double us = 0.5 - std::fabs(u);
    const double kReal = std::floor((2.0 * a / us + b) * u + mean.mean_ + 0.43);
    if (us >= 0.07 && v <= vr) return static_cast<std::uint64_t>(kReal);
    if (kReal < 0.0 || (us < 0.013 && v > us)) continue;
    const double lhs = std::log(v) + mean.logInvAlpha_ - std::log(a / (us * us) + b);
    const double rhs = -mean.mean_ + kReal * mean.logMean_ - std::lgamma(kReal + 1.0);
    if (lhs <= rhs) return static_cast<std::uint64_t>(kReal);
  }
}

}  // namespace sb::analysis
