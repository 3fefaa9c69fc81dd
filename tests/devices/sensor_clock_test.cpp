// SensorClockEstimator from synthetic arrivals built from a known answer: a sensor clock with a
// chosen offset and drift (+-50 ppm, the ICD's bound), star lists at 5 Hz with 140 ms exposures,
// each arriving a random non-negative delay after the end of its exposure.

#include "devices/sensor_clock.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <random>
#include <utility>
#include <vector>

namespace sb::devices {
namespace {

constexpr std::uint32_t kExposureUs = 140'000;
constexpr std::uint64_t kPeriodUs = 200'000;  // 5 Hz on the sensor's clock

struct Truth {
  double offsetNs;
  double driftPpm;
  double hostNs(double sensorUs) const { return offsetNs + sensorUs * 1000.0 * (1.0 + driftPpm * 1e-6); }
};

struct Arrivals {
  std::vector<StarList> lists;
  std::vector<Nanos> arrivals;
};

template <class Delay>
Arrivals simulate(const Truth& truth, std::uint64_t firstMidUs, int frames, std::mt19937_64& rng,
                  Delay delayNs) {
  Arrivals run;
  for (int i = 0; i < frames; ++i) {
    StarList list;
    list.frameCounter = static_cast<std::uint32_t>(i);
    list.exposureMidUs = firstMidUs + static_cast<std::uint64_t>(i) * kPeriodUs;
    list.exposureUs = kExposureUs;
    const double endUs = static_cast<double>(list.exposureMidUs) + kExposureUs / 2.0;
    const double arrival = truth.hostNs(endUs) + delayNs(rng);
    run.lists.push_back(list);
    run.arrivals.push_back(Nanos{static_cast<Nanos::rep>(std::llround(arrival))});
  }
  return run;
}

double uniformDelay(std::mt19937_64& rng) {
  return std::uniform_real_distribution<double>(0.0, 5e6)(rng);
}

// Worst |host time of exposure mid - truth| over every frame of the run.
double worstPlacementNs(const SensorClockEstimate& e, const Truth& truth, const Arrivals& run) {
  double worst = 0.0;
  for (const StarList& list : run.lists) {
    const double estimated = static_cast<double>(e.toHost(list.exposureMidUs).count());
    worst = std::max(worst, std::fabs(estimated - truth.hostNs(static_cast<double>(list.exposureMidUs))));
  }
  return worst;
}

TEST(SensorClock, SixtySecondsAt5HzPlaceExposuresWellInsideOneMillisecond) {
  std::mt19937_64 rng(7);
  for (double driftPpm : {-50.0, -21.5, 0.0, 12.0, 50.0}) {
    for (double offsetNs : {-3.6e12, 0.0, 1.234567e9}) {
      const Truth truth{offsetNs, driftPpm};
      // The sensor has been up an hour when the host starts listening.
      const Arrivals run = simulate(truth, 3'600'000'000ull, 300, rng, uniformDelay);
      SensorClockEstimator estimator;
      for (std::size_t i = 0; i < run.lists.size(); ++i) estimator.addStarList(run.lists[i], run.arrivals[i]);
      const SensorClockEstimate e = estimator.estimate();
      ASSERT_TRUE(e.valid);
      EXPECT_EQ(e.samples, 300u);
      // Tolerances from 200 seeds of this set-up: worst placement 250 us, worst drift error 7 ppm.
      EXPECT_NEAR(e.driftPpm, driftPpm, 8.0) << driftPpm << " " << offsetNs;
      EXPECT_LT(worstPlacementNs(e, truth, run), 400'000.0) << driftPpm << " " << offsetNs;
      // Uniform 0 .. 5 ms delays have a standard deviation of 5 / sqrt(12) ms.
      EXPECT_NEAR(e.residualStdNs, 5e6 / std::sqrt(12.0), 0.25e6);
    }
  }
}

TEST(SensorClock, LowerEnvelopeBeatsLeastSquaresOnOneSidedDelays) {
  std::mt19937_64 rng(11);
  const Truth truth{5e9, 33.0};
  const Arrivals run = simulate(truth, 1'000'000, 300, rng, uniformDelay);
  SensorClockEstimator estimator;
  for (std::size_t i = 0; i < run.lists.size(); ++i) estimator.addStarList(run.lists[i], run.arrivals[i]);
  const double envelope = worstPlacementNs(estimator.estimate(), truth, run);

  // Ordinary least squares of arrival on exposure end, the alternative the envelope replaces.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(run.lists.size());
  for (std::size_t i = 0; i < run.lists.size(); ++i) {
    const double x = (static_cast<double>(run.lists[i].exposureMidUs) + kExposureUs / 2.0) * 1000.0;
    const double y = static_cast<double>(run.arrivals[i].count()) - x;
    sx += x, sy += y, sxx += x * x, sxy += x * y;
  }
  const double slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
  const SensorClockEstimate ls{(sy - slope * sx) / n, slope * 1e6, 300, true, 0.0};
  const double leastSquares = worstPlacementNs(ls, truth, run);
  EXPECT_GT(leastSquares, 2e6);  // biased by the mean delay, 2.5 ms
  EXPECT_LT(envelope, 0.1 * leastSquares);
}

TEST(SensorClock, HeavyTailedDelaysAndStallsDoNotPullTheEstimate) {
  std::mt19937_64 rng(3);
  const Truth truth{-7.5e8, -50.0};
  const auto delay = [](std::mt19937_64& r) {
    double d = std::exponential_distribution<double>(1.0 / 0.8e6)(r);
    if (std::uniform_int_distribution<int>(0, 49)(r) == 0) d += 40e6;  // a 40 ms transport stall
    return std::min(d, 45e6);
  };
  const Arrivals run = simulate(truth, 123'456'789, 300, rng, delay);
  SensorClockEstimator estimator;
  for (std::size_t i = 0; i < run.lists.size(); ++i) estimator.addStarList(run.lists[i], run.arrivals[i]);
  const SensorClockEstimate e = estimator.estimate();
  ASSERT_TRUE(e.valid);
  EXPECT_NEAR(e.driftPpm, -50.0, 8.0);
  EXPECT_LT(worstPlacementNs(e, truth, run), 400'000.0);
}

TEST(SensorClock, ValidOnlyAfterEnoughSamplesOverEnoughTime) {
  std::mt19937_64 rng(5);
  const Truth truth{1e9, 20.0};
  const Arrivals run = simulate(truth, 0, 12, rng, uniformDelay);
  SensorClockEstimator estimator;
  EXPECT_FALSE(estimator.estimate().valid);
  EXPECT_EQ(estimator.estimate().samples, 0u);
  for (std::size_t i = 0; i < run.lists.size(); ++i) {
    estimator.addStarList(run.lists[i], run.arrivals[i]);
    // Ten samples at 5 Hz span 1.8 s, short of the 2 s minimum; the eleventh spans 2.0 s.
    EXPECT_EQ(estimator.estimate().valid, i >= 10) << i;
    EXPECT_EQ(estimator.estimate().samples, i + 1);
  }
  // Even a single sample gives a usable offset, within the 5 ms delay bound.
  SensorClockEstimator one;
  one.addStarList(run.lists[0], run.arrivals[0]);
  const double placed = static_cast<double>(one.estimate().toHost(run.lists[0].exposureMidUs).count());
  EXPECT_NEAR(placed, truth.hostNs(static_cast<double>(run.lists[0].exposureMidUs)), 5.1e6);
}

TEST(SensorClock, SensorRestartStartsAgainAndOtherFramesAreIgnored) {
  std::mt19937_64 rng(9);
  const Truth before{0.0, 10.0};
  const Arrivals first = simulate(before, 50'000'000, 50, rng, uniformDelay);
  SensorClockEstimator estimator;
  for (std::size_t i = 0; i < first.lists.size(); ++i) {
    estimator.add(ReceivedFrame{first.lists[i], first.arrivals[i]});
    estimator.add(ReceivedFrame{HealthFrame{first.lists[i].exposureMidUs, 0, 0, 0},
                                first.arrivals[i] + Nanos{40'000'000}});
  }
  EXPECT_EQ(estimator.estimate().samples, 50u);
  estimator.addStarList(first.lists.back(), first.arrivals.back() + Nanos{1});  // a repeat is ignored
  EXPECT_EQ(estimator.estimate().samples, 50u);

  // Powered up again: its time restarts near zero, on a new offset.
  const Truth after{static_cast<double>(first.arrivals.back().count()) + 1e9, 10.0};
  const Arrivals second = simulate(after, 100'000, 40, rng, uniformDelay);
  for (std::size_t i = 0; i < second.lists.size(); ++i)
    estimator.addStarList(second.lists[i], second.arrivals[i]);
  const SensorClockEstimate e = estimator.estimate();
  EXPECT_EQ(e.samples, 40u);
  ASSERT_TRUE(e.valid);
  EXPECT_LT(worstPlacementNs(e, after, second), 500'000.0);
}

TEST(SensorClock, SlidingWindowFollowsTheLatestSamples) {
  std::mt19937_64 rng(13);
  const Truth truth{2e9, -35.0};
  const Arrivals run = simulate(truth, 0, 1000, rng, uniformDelay);
  SensorClockEstimator estimator(
      SensorClockEstimator::Options{200, 10, std::chrono::milliseconds(2000), 100.0});
  for (std::size_t i = 0; i < run.lists.size(); ++i) estimator.addStarList(run.lists[i], run.arrivals[i]);
  const SensorClockEstimate e = estimator.estimate();
  EXPECT_EQ(e.samples, 200u);
  ASSERT_TRUE(e.valid);
  // 40 s of window: from 200 seeds, worst drift error 16 ppm, worst placement 410 us.
  EXPECT_NEAR(e.driftPpm, -35.0, 20.0);
  const double last = static_cast<double>(e.toHost(run.lists.back().exposureMidUs).count());
  EXPECT_NEAR(last, truth.hostNs(static_cast<double>(run.lists.back().exposureMidUs)), 500'000.0);
}

// The fit made from scratch over the samples held, as the estimator made it at every sample
// before it kept running state: the reference its incremental fit must match to the bit.
SensorClockEstimate fitFromScratch(const std::deque<std::pair<double, double>>& xr, double refHostNs,
                                   double refSensorNs, const SensorClockEstimator::Options& o) {
  std::vector<std::pair<double, double>> hull;
  double meanX = 0.0;
  for (const auto& p : xr) {
    meanX += p.first;
    while (hull.size() >= 2) {
      const auto& a = hull[hull.size() - 2];
      const auto& b = hull.back();
      if ((b.first - a.first) * (p.second - a.second) - (b.second - a.second) * (p.first - a.first) > 0.0)
        break;
      hull.pop_back();
    }
    hull.push_back(p);
  }
  meanX /= static_cast<double>(xr.size());
  double slope = 0.0, intercept = hull.front().second;
  if (hull.size() >= 2) {
    std::size_t j = 0;
    while (j + 2 < hull.size() && hull[j + 1].first < meanX) ++j;
    slope = (hull[j + 1].second - hull[j].second) / (hull[j + 1].first - hull[j].first);
    intercept = hull[j].second - slope * hull[j].first;
    const double maxSlope = o.maxAbsDriftPpm * 1e-6;
    if (std::fabs(slope) > maxSlope) {
      slope = std::clamp(slope, -maxSlope, maxSlope);
      intercept = hull.front().second - slope * hull.front().first;
      for (const auto& p : hull) intercept = std::min(intercept, p.second - slope * p.first);
    }
  }
  double sum = 0.0, sumSq = 0.0;
  for (const auto& p : xr) {
    const double d = p.second - (intercept + slope * p.first);
    sum += d;
    sumSq += d * d;
  }
  const double n = static_cast<double>(xr.size());
  SensorClockEstimate e;
  e.driftPpm = slope * 1e6;
  e.offsetNs = refHostNs + intercept - refSensorNs * (1.0 + slope);
  e.samples = xr.size();
  e.residualStdNs = std::sqrt(std::max(0.0, sumSq / n - (sum / n) * (sum / n)));
  e.valid = hull.size() >= 2 && xr.size() >= o.minSamples &&
            xr.back().first - xr.front().first >= static_cast<double>(Nanos(o.minSpan).count());
  return e;
}

TEST(SensorClock, TheRunningFitIsTheFitFromScratchToTheBitAtEverySampleAndAfterTheWindowSlides) {
  std::mt19937_64 rng(29);
  const Truth truth{7e9, 42.0};
  const Arrivals run = simulate(truth, 3'000'000, 600, rng, uniformDelay);
  const SensorClockEstimator::Options options{250, 10, std::chrono::milliseconds(2000), 100.0};
  SensorClockEstimator everyFrame(options);
  SensorClockEstimator nowAndThen(options);
  std::deque<std::pair<double, double>> held;
  const std::uint64_t refSensorNs = run.lists.front().exposureMidUs * 1000u + kExposureUs * 500u;
  const Nanos refHost = run.arrivals.front();
  for (std::size_t i = 0; i < run.lists.size(); ++i) {
    everyFrame.addStarList(run.lists[i], run.arrivals[i]);
    nowAndThen.addStarList(run.lists[i], run.arrivals[i]);
    const std::uint64_t endNs = run.lists[i].exposureMidUs * 1000u + kExposureUs * 500u;
    const double x = static_cast<double>(endNs - refSensorNs);
    held.emplace_back(x, static_cast<double>((run.arrivals[i] - refHost).count()) - x);
    if (held.size() > options.maxSamples) held.pop_front();
    const SensorClockEstimate want =
        fitFromScratch(held, static_cast<double>(refHost.count()), static_cast<double>(refSensorNs), options);
    const SensorClockEstimate got = everyFrame.estimate();
    ASSERT_EQ(got.offsetNs, want.offsetNs) << "sample " << i;
    ASSERT_EQ(got.driftPpm, want.driftPpm) << "sample " << i;
    ASSERT_EQ(got.residualStdNs, want.residualStdNs) << "sample " << i;
    ASSERT_EQ(got.samples, want.samples) << "sample " << i;
    ASSERT_EQ(got.valid, want.valid) << "sample " << i;
    if (i % 97 == 0 || i + 1 == run.lists.size()) {
      const SensorClockEstimate late = nowAndThen.estimate();
      ASSERT_EQ(late.offsetNs, want.offsetNs) << "sample " << i;
      ASSERT_EQ(late.residualStdNs, want.residualStdNs) << "sample " << i;
    }
  }
}

}  // namespace
}  // namespace sb::devices
