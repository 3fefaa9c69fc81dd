// Speed of the section-5 calibration on the paper's grid (81 positions, 16 deg x 16 deg). The
// calibration must take under 50 ms (issue 8).

#include <benchmark/benchmark.h>

#include <vector>

#include "analysis/calibration.h"
#include "analysis/random.h"
#include "analysis/star_accuracy.h"

namespace {

using namespace sb::analysis;

struct Grid {
  std::vector<GridRecord> records;
  Grid() {
    BenchGeometryParams truth = BenchGeometryParams::paperDefaults();
    truth.focalPx += 3.0;
    truth.principalXPx += 2.0;
    truth.principalYPx -= 1.5;
    truth.distortion.k1 = 0.02;
    truth.mountXDeg = 0.05;
    truth.mountYDeg = -0.04;
    truth.mountZDeg = 0.3;
    truth.collimatorAzimuthDeg = 0.03;
    truth.collimatorElevationDeg = -0.02;
    const auto geometry = *BenchGeometry::create(truth);
    records = *gridRecordsFromGeometry(geometry, *squareGrid(8.0, 2.0));
    // The S-curve residue of a real grid (about 0.05 px) as noise.
    Random rng(81);
    for (auto& r : records) {
      r.xPx += rng.normal(0.0, 0.05);
      r.yPx += rng.normal(0.0, 0.05);
    }
  }
};

const Grid& grid() {
  static const Grid g;
  return g;
}

void BM_Calibrate81Full(benchmark::State& state) {
  const auto& records = grid().records;
  for (auto _ : state) benchmark::DoNotOptimize(calibrate(records));
}
BENCHMARK(BM_Calibrate81Full)->Unit(benchmark::kMillisecond);

void BM_Calibrate81FullK2(benchmark::State& state) {
  const auto& records = grid().records;
  CalibrationOptions o;
  o.fitK2 = true;
  for (auto _ : state) benchmark::DoNotOptimize(calibrate(records, o));
}
BENCHMARK(BM_Calibrate81FullK2)->Unit(benchmark::kMillisecond);

void BM_Calibrate81Folded(benchmark::State& state) {
  const auto& records = grid().records;
  CalibrationOptions o;
  o.parametrisation = Parametrisation::PrincipalPointAndRoll;
  for (auto _ : state) benchmark::DoNotOptimize(calibrate(records, o));
}
BENCHMARK(BM_Calibrate81Folded)->Unit(benchmark::kMillisecond);

// The paper's whole section 5: calibrate, assess, compensate, recalibrate, assess.
void BM_CalibrateBeforeAfter81(benchmark::State& state) {
  const auto& records = grid().records;
  const ScurveModels models{HarmonicModel::fromSine(SineModel{0.062, -2.56, 0.0}),
                            HarmonicModel::fromSine(SineModel{0.05, 1.1, 0.0})};
  for (auto _ : state) benchmark::DoNotOptimize(calibrateBeforeAfter(records, CalibrationOptions{}, models));
}
BENCHMARK(BM_CalibrateBeforeAfter81)->Unit(benchmark::kMillisecond);

}  // namespace
