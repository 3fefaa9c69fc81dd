// Speed of the S-curve data path on the paper's scan size (150 positions, 3 px).
// The sine fit of a 150-point S-curve must take under 50 us.

#include <benchmark/benchmark.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "analysis/compensation.h"
#include "analysis/optics.h"
#include "analysis/random.h"
#include "analysis/scurve.h"
#include "analysis/sine_fit.h"

namespace {

using namespace sb::analysis;

constexpr double kTwoPi = 2.0 * std::numbers::pi;

struct Data {
  BenchGeometry geometry = *BenchGeometry::create(BenchGeometryParams::paperDefaults());
  std::vector<ScanPosition> scan;
  std::vector<double> x, delta;
  Data() {
    Random rng(16);
    for (int i = 0; i < 150; ++i) {
      const double cmd = 0.0004 * i;
      const double truePx = geometry.imagePoint(cmd, 0.0)->xPx;
      const double d = 0.062 * std::sin(kTwoPi * truePx - 2.56) + rng.normal(0.0, 0.03);
      scan.push_back(ScanPosition{cmd, 0.0, truePx + d, 0.13, 20});
      x.push_back(truePx);
      delta.push_back(d);
    }
  }
};

const Data& data() {
  static const Data d;
  return d;
}

void BM_FitSine150(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(fitSine(d.x, d.delta));
}
BENCHMARK(BM_FitSine150)->Unit(benchmark::kMicrosecond);

void BM_FitHarmonicsK3_150(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(fitHarmonics(d.x, d.delta, 3));
}
BENCHMARK(BM_FitHarmonicsK3_150)->Unit(benchmark::kMicrosecond);

void BM_ExtractOptics150(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(extractScurveOptics(d.scan, ScanAxis::Outer, d.geometry));
}
BENCHMARK(BM_ExtractOptics150)->Unit(benchmark::kMicrosecond);

void BM_ExtractLinear150(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(extractScurveLinear(d.scan, ScanAxis::Outer));
}
BENCHMARK(BM_ExtractLinear150)->Unit(benchmark::kMicrosecond);

void BM_ExtractLinearJoint150(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) benchmark::DoNotOptimize(extractScurveLinearJoint(d.scan, ScanAxis::Outer));
}
BENCHMARK(BM_ExtractLinearJoint150)->Unit(benchmark::kMicrosecond);

void BM_ExtractFitCompensate150(benchmark::State& state) {
  const Data& d = data();
  for (auto _ : state) {
    const auto ex = extractScurveOptics(d.scan, ScanAxis::Outer, d.geometry);
    const auto fit = fitScurve(*ex);
    benchmark::DoNotOptimize(compensateScurve(*ex, fit->model()));
  }
}
BENCHMARK(BM_ExtractFitCompensate150)->Unit(benchmark::kMicrosecond);

}  // namespace
