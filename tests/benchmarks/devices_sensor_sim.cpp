// How many exposures per second the simulated star sensor renders, centroids and encodes: the
// in-process pipeline needs >= 10,000 frames/s, so the sensor alone must be well above that.

#include <benchmark/benchmark.h>

#include <vector>

#include "devices/sim/sensor_model.h"
#include "devices/sim/simulated_sensor.h"

namespace {

using namespace sb::devices;
using namespace sb::devices::sim;

class StillTruth final : public BenchTruth {
 public:
  FrameAngles trueAngles(Nanos) const override { return {0.0123, -0.0456}; }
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

// The whole sensor in its unthrottled mode: truth -> render -> centroid -> star-list bytes.
void BM_SensorUnthrottled(benchmark::State& state) {
  StillTruth truth;
  SimulatedSensorOptions options;
  options.unthrottled = true;
  options.unthrottledBurst = 64;
  options.testMode = state.range(0) != 0;
  auto sensor = SimulatedSensor::create(SensorSimParams::calibrated(), options, truth, Nanos{0}).value();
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
  state.SetLabel(options.testMode ? "star lists + windows" : "star lists");
}
BENCHMARK(BM_SensorUnthrottled)->Arg(0)->Arg(1);

}  // namespace
