// How many exposures per second the simulated star sensor renders, centroids and encodes: the
// in-process pipeline needs >= 10,000 frames/s, so the sensor alone must be well above that.

#include <benchmark/benchmark.h>

#include <string>
#include <vector>

#include "devices/sim/sensor_model.h"
#include "devices/sim/simulated_sensor.h"

namespace {

using namespace sb::devices;
using namespace sb::devices::sim;

class StillTruth final : public BenchTruth {
 public:
  FrameAngles trueAngles(Nanos) const override { return {8.0123, -0.0456}; }  // off axis: the field PSF is on
  StarLight starLight(Nanos) const override { return {true, 4.0, 560, 820}; }
};

void BM_RenderAndCentroid(benchmark::State& state) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  sb::analysis::Random random(1);
  RenderedExposure exposure;
  OnBoardResult result;
  const ExposureSample sample{{0.0123, -0.0456}, {true, 4.0, 560, 820}};
  for (auto _ : state) {
    (void)model.renderExposure({&sample, 1}, model.params().timing.exposure, random, exposure);
    model.centroidOnBoard(exposure, result);
    benchmark::DoNotOptimize(result.spots.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderAndCentroid);

// A star moving 2 px during the exposure: five sub-instants rendered apart on a wider window.
void BM_RenderAndCentroidSmeared(benchmark::State& state) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  sb::analysis::Random random(1);
  RenderedExposure exposure;
  OnBoardResult result;
  std::vector<ExposureSample> samples;
  for (int i = 0; i < 5; ++i) samples.push_back({{0.0123 + 0.008 * i, -0.0456}, {true, 4.0, 560, 820}});
  for (auto _ : state) {
    (void)model.renderExposure(samples, model.params().timing.exposure, random, exposure);
    model.centroidOnBoard(exposure, result);
    benchmark::DoNotOptimize(result.spots.data());
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RenderAndCentroidSmeared);

// The lab preset (pixel response map, field PSF with its coma component) at 8 deg off axis, where
// every part of the model is on; a still star renders once per position, a moving one every time.
void BM_RenderAndCentroidLab(benchmark::State& state) {
  const auto model = SensorModel::create(SensorSimParams::lab()).value();
  sb::analysis::Random random(1);
  RenderedExposure exposure;
  OnBoardResult result;
  const bool moving = state.range(0) != 0;
  double outer = 8.0123;
  for (auto _ : state) {
    if (moving) outer += 1e-5;  // a new position every exposure: no reuse of the noise-free image
    const ExposureSample sample{{outer, -0.0456}, {true, 4.0, 560, 820}};
    (void)model.renderExposure({&sample, 1}, model.params().timing.exposure, random, exposure);
    model.centroidOnBoard(exposure, result);
    benchmark::DoNotOptimize(result.spots.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(moving ? "new position every exposure" : "still star");
}
BENCHMARK(BM_RenderAndCentroidLab)->Arg(0)->Arg(1);

// The whole sensor in its unthrottled mode: truth -> render -> centroid -> star-list bytes.
void BM_SensorUnthrottled(benchmark::State& state) {
  StillTruth truth;
  SimulatedSensorOptions options;
  options.unthrottled = true;
  options.unthrottledBurst = 64;
  options.testMode = state.range(0) != 0;
  const bool lab = state.range(1) != 0;
  auto sensor = SimulatedSensor::create(lab ? SensorSimParams::lab() : SensorSimParams::ideal(), options,
                                        truth, Nanos{0})
                    .value();
  std::vector<std::uint8_t> bytes;
  bytes.reserve(1 << 16);
  Nanos now{0};
  for (auto _ : state) {
    bytes.clear();
    now += std::chrono::milliseconds{1};
    sensor->produce(now, bytes);
    benchmark::DoNotOptimize(bytes.data());
  }
  state.SetItemsProcessed(state.iterations() * options.unthrottledBurst);
  state.SetLabel(std::string(lab ? "lab, " : "ideal, ") +
                 (options.testMode ? "star lists + windows" : "star lists"));
}
BENCHMARK(BM_SensorUnthrottled)->Args({0, 0})->Args({1, 0})->Args({0, 1})->Args({1, 1});

}  // namespace
