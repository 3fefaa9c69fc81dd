// The simulated sensor renders and centroids one spot per star per frame: pixel model + centre of
// gravity of a 5 x 5 window must reach >= 1e6 spots/s on one core (items_per_second).
#include <benchmark/benchmark.h>

#include <array>

#include "analysis/centroid.h"
#include "analysis/pixel_model.h"
#include "analysis/random.h"

namespace {

using namespace sb::analysis;

const PixelResponse kTable1 = *PixelResponse::make(SensitiveArea::Right, 0.8);

template <bool kDirect>
void spotAndCog(benchmark::State& state) {
  std::array<double, 25> grey{};
  const PixelWindow window = PixelWindow::centred(512, 512, 5);
  const CogOptions cog{2.0, ThresholdConvention::Raw};
  double x0 = 511.6;
  double sink = 0.0;
  for (auto _ : state) {
    x0 += 0.0137;  // a new sub-pixel position every spot, as a scan would
    if (x0 > 512.4) x0 -= 0.8;
    const Spot spot{x0, 512.1, 0.5, 400.0};
    if constexpr (kDirect) {
      (void)renderSpotDirect(spot, kTable1, window, grey);
    } else {
      (void)renderSpot(spot, kTable1, window, grey);
    }
    const Centroid c = centreOfGravity(ImageView{window.col0, window.row0, 5, 5, grey}, cog);
    sink += c.xPx;
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_SpotRenderAndCog5x5(benchmark::State& state) {
  spotAndCog<false>(state);
}
void BM_SpotRenderDirectAndCog5x5(benchmark::State& state) {
  spotAndCog<true>(state);
}
BENCHMARK(BM_SpotRenderAndCog5x5);
BENCHMARK(BM_SpotRenderDirectAndCog5x5);

// With the full detector chain the simulated sensor uses: shot noise, background, read noise,
// full well and quantisation.
void BM_SpotWithDetectorAndCog5x5(benchmark::State& state) {
  std::array<double, 25> grey{};
  const PixelWindow window = PixelWindow::centred(512, 512, 5);
  DetectorEffects fx;
  fx.electronsPerGrey = 2.47;
  fx.backgroundGrey = 0.02;
  fx.noiseStdGrey = 0.2;
  fx.fullWellGrey = 255.0;
  fx.quantise = true;
  Random random(1);
  double x0 = 511.6;
  double sink = 0.0;
  for (auto _ : state) {
    x0 += 0.0137;
    if (x0 > 512.4) x0 -= 0.8;
    (void)renderSpot(Spot{x0, 512.1, 0.5, 400.0}, kTable1, window, grey);
    (void)applyDetector(fx, random, grey);
    sink += centreOfGravity(ImageView{window.col0, window.row0, 5, 5, grey}, CogOptions{2.0}).xPx;
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SpotWithDetectorAndCog5x5);

void BM_GaussianFit5x5(benchmark::State& state) {
  std::array<double, 25> grey{};
  const PixelWindow window = PixelWindow::centred(512, 512, 5);
  (void)renderSpot(Spot{512.23, 511.9, 0.7, 400.0}, PixelResponse::full(), window, grey);
  double sink = 0.0;
  for (auto _ : state) {
    sink += gaussianFit(ImageView{window.col0, window.row0, 5, 5, grey}).xPx;
    benchmark::DoNotOptimize(sink);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GaussianFit5x5);

}  // namespace
