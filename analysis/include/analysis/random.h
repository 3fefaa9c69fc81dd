#pragma once
// The project's own seeded random source. The standard library's engines are portable but its
// distributions are not (libstdc++, libc++ and MSVC draw different normals from one seed), and a
// simulated campaign must replay bit for bit, so every algorithm here is fixed code, not the
// standard library's:
//   engine   xoshiro256** (Blackman & Vigna), state seeded through splitmix64;
//   uniform  the top 53 bits of one draw, times 2^-53: [0, 1), every double a multiple of 2^-53;
//   normal   Boost.Random's ziggurat (boost::random::normal_distribution: header-only, the same
//            code and tables on every platform; 128 layers, Marsaglia's exponential-rejection
//            tail), driven by this engine: one 64-bit draw for ~99 % of the variates and no log or
//            sqrt, where the polar method it replaced (issue 13) spent two draws, a log and a sqrt
//            a pair (a Boost release that changed the algorithm would fail random_test's golden
//            values);
//   Poisson  exact for every mean: sequential inversion for mean < 10, Hormann's PTRS
//            (transformed rejection with squeeze, 1993) for mean >= 10; both are exact samplers,
//            so shot noise of 1e6 electrons has the right distribution, not a normal stand-in.
// Only std::log/exp/sqrt/lgamma of the C library enter (exp and log only in the ziggurat's rare
// edge and tail cases); sqrt is exact by IEEE 754, the others are within an ulp on every mainstream
// libm, which can flip a rejection decision with probability of order 1e-16 per draw.
//
// Not thread-safe: one Random per thread or per simulated instrument, derived with split().

#include <array>
#include <cstdint>
#include <limits>

namespace sb::analysis {

// One splitmix64 step: advances `state` and returns the mixed value (Steele, Lea & Flood 2014).
std::uint64_t splitmix64(std::uint64_t& state) noexcept;

// A Poisson distribution's constants (the exp of the small-mean search, PTRS's square root, logs
// and shape), computed once for a mean that many draws share: a still image's pixel draws a new
// variate every frame from the same mean. Random::poisson(PoissonMean(m)) is poisson(m) to the bit.
class PoissonMean {
 public:
  explicit PoissonMean(double mean) noexcept;
  PoissonMean() noexcept : PoissonMean(0.0) {}

 private:
  friend class Random;
  double mean_ = 0.0;      // clamped to (0, 1e15]; 0 draws nothing
  double expMinus_ = 0.0;  // exp(-mean), mean < 10
  double logMean_ = 0.0;   // PTRS, mean >= 10
  double a_ = 0.0;
  double b_ = 0.0;
  double logInvAlpha_ = 0.0;
  double vr_ = 0.0;
};

class Random {
 public:
  using result_type = std::uint64_t;  // also a UniformRandomBitGenerator, for std::shuffle

  explicit Random(std::uint64_t seed) noexcept;

  // An independent substream: seeded from this source's state and `stream` through splitmix64,
  // without advancing this source. split(k) is the same object every time for the same parent.
  Random split(std::uint64_t stream) const noexcept;

  std::uint64_t nextU64() noexcept;
  double uniform() noexcept;                      // [0, 1)
  double uniform(double lo, double hi) noexcept;  // [lo, hi)
  double normal() noexcept;                       // mean 0, std 1
  double normal(double mean, double stdDev) noexcept;
  // Mean <= 0 or not finite gives 0 (no light, no electrons); means above 1e15 are clamped there.
  std::uint64_t poisson(double mean) noexcept;
  std::uint64_t poisson(const PoissonMean& mean) noexcept;

  static constexpr result_type min() noexcept { return 0; }
  static constexpr result_type max() noexcept { return std::numeric_limits<result_type>::max(); }
  result_type operator()() noexcept { return nextU64(); }

 private:
  Random() = default;
  std::uint64_t poissonSmall(const PoissonMean& mean) noexcept;
  std::uint64_t poissonPtrs(const PoissonMean& mean) noexcept;

  std::array<std::uint64_t, 4> s_{};
};

}  // namespace sb::analysis
