// The lab preset's pixel response map and field-dependent optics (docs/simulated-sensor.md).
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <numeric>

#include "devices/sim/sensor_model.h"
#include "support/lab_scan.h"

namespace sb::devices::sim {
namespace {

TEST(SensorPixelMap, EntriesAreAPureFunctionOfSeedAndPixelWithTheConfiguredScatter) {
  // The lab preset has no random centre scatter (docs/simulated-sensor.md): a chip that has.
  auto map = SensorSimParams::lab().map;
  map.centreScatterPx = 0.04;
  EXPECT_EQ(pixelMapEntry(map, 7, 100, 200).shape.dxPx, pixelMapEntry(map, 7, 100, 200).shape.dxPx);
  EXPECT_NE(pixelMapEntry(map, 7, 100, 200).shape.dxPx, pixelMapEntry(map, 8, 100, 200).shape.dxPx);
  double sx = 0, sxx = 0, sg = 0, sgg = 0, sd = 0, sdd = 0;
  int hot = 0;
  const int n = 200 * 200;
  for (int r = 0; r < 200; ++r) {
    for (int c = 0; c < 200; ++c) {
      const auto e = pixelMapEntry(map, 7, c, r);
      // Remove the shared-layout part (+-offset by column parity) to see the random scatter.
      const double dx = e.shape.dxPx - (c % 2 == 0 ? 1.0 : -1.0) * map.sharedOffsetXPx;
      sx += dx;
      sxx += dx * dx;
      sg += e.gain;
      sgg += e.gain * e.gain;
      if (e.hot) ++hot;
      const double dark = e.darkGrey - (e.hot ? map.hotPixelGrey : 0.0);
      sd += dark;
      sdd += dark * dark;
    }
  }
  EXPECT_NEAR(sx / n, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(sxx / n), map.centreScatterPx, 0.002);
  EXPECT_NEAR(sg / n, 1.0, 0.001);
  EXPECT_NEAR(std::sqrt(sgg / n - (sg / n) * (sg / n)), map.prnu, 0.0005);
  EXPECT_NEAR(std::sqrt(sdd / n), map.dsnuGrey, 0.003);
  EXPECT_NEAR(hot, n * map.hotPixelFraction, 4.0 * std::sqrt(n * map.hotPixelFraction) + 1);
}

TEST(SensorFieldOptics, OnAxisThePsfIsTheCoreOffAxisItSharpensGainsComaAndLosesLight) {
  const auto model = SensorModel::create(SensorSimParams::lab()).value();
  const auto& o = model.params().optics;
  const auto centre = model.localPsf(o.principalXPx, o.principalYPx);
  EXPECT_DOUBLE_EQ(centre.coreSigmaPx, model.params().pixel.sigmaPx);
  EXPECT_DOUBLE_EQ(centre.comaWeight, 0.0);
  EXPECT_DOUBLE_EQ(centre.illumination, 1.0);
  const auto p8 = model.truePosition({8.0, 0.0}).value();
  const auto edge = model.localPsf(p8.xPx, p8.yPx);
  const double t = 8.0 / 10.0;
  // The sharper edge core (12 % x t^2), the focal plane's tilt (the variance 5 % smaller at the +x
  // edge, linearly in x: u = the image's x offset / 512 px), then the astigmatism: along the radial
  // x the variance is smaller by 0.3 t^2, along y larger (the 8 deg point sits on the x axis but for
  // the -0.04 deg roll).
  const double u = (p8.xPx - o.principalXPx) / 512.0;
  const double core = 0.325 * (1.0 - 0.12 * t * t) * std::sqrt(1.0 - 0.05 * u);
  EXPECT_NEAR(edge.coreSigmaPx, core * std::sqrt(1.0 - 0.3 * t * t), 1e-3);
  EXPECT_NEAR(edge.coreSigmaYPx, core * std::sqrt(1.0 + 0.3 * t * t), 1e-3);
  EXPECT_DOUBLE_EQ(centre.coreSigmaYPx, centre.coreSigmaPx);
  // The comatic shoulder: 25 % x t of the light, 0.15 px x t radially outwards (+x here).
  EXPECT_NEAR(edge.comaWeight, 0.25 * t, 1e-3);
  EXPECT_NEAR(edge.comaDxPx, 0.15 * t, 1e-3);
  EXPECT_NEAR(edge.comaSigmaPx, 0.40, 1e-12);
  // cos^4 (no extra vignetting in this preset).
  EXPECT_NEAR(edge.illumination, std::pow(std::cos(8.0 * std::numbers::pi / 180.0), 4), 2e-3);
  // The ideal preset has one PSF everywhere.
  const auto ideal = SensorModel::create(SensorSimParams::ideal()).value();
  const auto flat = ideal.localPsf(p8.xPx, p8.yPx);
  EXPECT_DOUBLE_EQ(flat.coreSigmaPx, 0.333);
  EXPECT_DOUBLE_EQ(flat.coreSigmaYPx, 0.333);
  EXPECT_DOUBLE_EQ(flat.comaWeight, 0.0);
  EXPECT_DOUBLE_EQ(flat.illumination, 1.0);
}

TEST(SensorLabModel, ReusingTheNoiseFreeImageChangesNoPixel) {
  // A still star's noise-free image is kept between exposures: the grey levels must be exactly
  // those of a fresh render with the same random stream.
  const auto model = SensorModel::create(SensorSimParams::lab()).value();
  const ExposureSample sample{{4.0123, 0.0456}, {true, 4.0, 560, 820}};
  analysis::Random a(5), b(5);
  RenderedExposure reused;
  for (int k = 0; k < 3; ++k) {
    RenderedExposure fresh;
    ASSERT_TRUE(model.renderExposure({&sample, 1}, model.params().timing.exposure, a, reused));
    ASSERT_TRUE(model.renderExposure({&sample, 1}, model.params().timing.exposure, b, fresh));
    model.realiseAll(reused);
    model.realiseAll(fresh);
    EXPECT_EQ(reused.grey, fresh.grey);
  }
}

TEST(SensorLabModel, AStarThatMovedByLessThanTheToleranceKeepsItsImageWithinTheBound) {
  // The settling wobble moves a still star by < 1e-6 px: its noise-free image is reused, so it
  // stays the one of where the star was rendered, within |move| x the image's gradient of the exact
  // one; a larger move renders anew.
  const auto model = SensorModel::create(SensorSimParams::lab()).value();
  const auto light = StarLight{true, 4.0, 560, 820};
  const ExposureSample first{{0.0123, 0.0456}, light};
  const ExposureSample wobble{{0.0123 + 1.5e-8, 0.0456 - 1.5e-8}, light};
  const ExposureSample moved{{0.0123 + 4e-7, 0.0456}, light};
  const auto p0 = model.truePosition(first.angles).value();
  const auto p1 = model.truePosition(wobble.angles).value();
  const auto p2 = model.truePosition(moved.angles).value();
  const double wobblePx = std::max(std::abs(p1.xPx - p0.xPx), std::abs(p1.yPx - p0.yPx));
  ASSERT_GT(wobblePx, 1e-8);
  ASSERT_LT(wobblePx, 1e-6);
  ASSERT_GT(std::abs(p2.xPx - p0.xPx), 1e-6);
  const auto exposure = model.params().timing.exposure;
  analysis::Random random(3);
  RenderedExposure kept;
  ASSERT_TRUE(model.renderExposure({&first, 1}, exposure, random, kept));
  model.realiseAll(kept);  // every pixel integrated, not only those that may reach the threshold
  const auto firstImage = kept.cleanGrey;
  ASSERT_TRUE(model.renderExposure({&wobble, 1}, exposure, random, kept));
  model.realiseAll(kept);
  EXPECT_EQ(kept.cleanGrey, firstImage);
  RenderedExposure exact;
  ASSERT_TRUE(model.renderExposure({&wobble, 1}, exposure, random, exact));
  model.realiseAll(exact);
  ASSERT_EQ(exact.cleanGrey.size(), firstImage.size());
  // A pixel's share changes by at most 2 / (sigma sqrt(2 pi)) per px of move along each axis.
  const double total = std::accumulate(firstImage.begin(), firstImage.end(), 0.0);
  const double bound = total * 2.0 * 2.0 / (0.25 * std::sqrt(2.0 * std::numbers::pi)) * wobblePx;
  double largest = 0.0;
  for (std::size_t k = 0; k < firstImage.size(); ++k)
    largest = std::max(largest, std::abs(exact.cleanGrey[k] - firstImage[k]));
  EXPECT_LT(largest, bound);
  EXPECT_GT(largest, 0.0);  // the exact image did move
  ASSERT_TRUE(model.renderExposure({&moved, 1}, exposure, random, kept));
  model.realiseAll(kept);
  EXPECT_NE(kept.cleanGrey, firstImage);
}

// The sensor draws only the pixels that may reach the threshold. A pixel's
// grey is a function of the exposure's noise key, the pixel and its noise-free mean: realising the
// whole window first must give the same grey levels on every pixel drawn, and the same star list.
void expectSparseIsFull(const SensorSimParams& params, std::uint64_t seed) {
  const auto model = SensorModel::create(params).value();
  analysis::Random path(seed);
  analysis::Random sparseNoise(seed + 1), fullNoise(seed + 1);
  RenderedExposure sparse, full;
  OnBoardResult sparseList, fullList;
  int starsCompared = 0;
  int drawnTotal = 0, windowTotal = 0;
  double outer = 0.0;
  for (int frame = 0; frame < 300; ++frame) {
    // New sub-pixel places every third exposure, a star moving during the exposure every other one
    // (three distinct spots), and still exposures between (the kept image, drawn again).
    if (frame % 3 == 0) outer = path.uniform(-0.2, 0.2);
    const double smear = frame % 2 == 0 ? 1e-4 : 0.0;
    std::array<ExposureSample, 3> samples{};
    for (std::size_t i = 0; i < samples.size(); ++i)
      samples[i] = ExposureSample{{outer + smear * static_cast<double>(i), 0.05}, {true, 4.5, 560, 820}};
    const auto exposure = model.params().timing.exposure;
    ASSERT_TRUE(model.renderExposure(samples, exposure, sparseNoise, sparse));
    ASSERT_TRUE(model.renderExposure(samples, exposure, fullNoise, full));
    model.realiseAll(full);
    model.centroidOnBoard(sparse, sparseList);
    model.centroidOnBoard(full, fullList);
    ASSERT_EQ(sparseList.spots.size(), fullList.spots.size()) << "frame " << frame;
    for (std::size_t i = 0; i < sparseList.spots.size(); ++i) {
      // Every field of the record, exactly (StarRecord's own equality).
      EXPECT_TRUE(sparseList.spots[i].record == fullList.spots[i].record)
          << "frame " << frame << " star " << i;
      ++starsCompared;
    }
    int drawn = 0;
    for (std::size_t k = 0; k < sparse.grey.size(); ++k) {
      if (sparse.realised[k] == 0) continue;
      ++drawn;
      ASSERT_EQ(sparse.grey[k], full.grey[k]) << "frame " << frame << " pixel " << k;
      ASSERT_EQ(sparse.cleanGrey[k], full.cleanGrey[k]) << "frame " << frame << " pixel " << k;
    }
    // Far fewer pixels than the window are drawn; every pixel left out, and every pixel not even
    // integrated, has a noise-free grey under the threshold-reach floor (the full render's exact
    // value, not a noisy draw) and came out dark in the full image.
    EXPECT_LT(drawn, static_cast<int>(sparse.grey.size()) / 2);
    drawnTotal += drawn;
    windowTotal += static_cast<int>(sparse.grey.size());
    const double floor = model.thresholdReachFloorGrey();
    for (std::size_t k = 0; k < full.grey.size(); ++k) {
      if (sparse.realised[k] == 0) {
        ASSERT_LT(full.cleanGrey[k], floor) << "frame " << frame << " pixel " << k;
        EXPECT_LT(full.grey[k], params.onBoard.thresholdGrey);
      }
      if (sparse.cleanReady[k] == 0) {
        ASSERT_LT(full.cleanGrey[k], floor) << "frame " << frame << " pixel " << k;
      }
    }
  }
  EXPECT_EQ(starsCompared, 300);
  // A 4.5 Mv star: about 10 of the window's 121 pixels drawn (lab 8 %, ideal 7 %).
  EXPECT_LT(drawnTotal * 100, windowTotal * 12);
}

TEST(SensorLabModel, DrawingOnlyThePixelsThatCanMatterGivesTheFullImagesStarList) {
  expectSparseIsFull(SensorSimParams::lab(), 7);
}

TEST(SensorIdealModel, DrawingOnlyThePixelsThatCanMatterGivesTheFullImagesStarList) {
  expectSparseIsFull(SensorSimParams::ideal(), 8);
}

TEST(SensorLabModel, TheThresholdReachFloorLeavesOutOnlyPixelsThatAlmostNeverReachIt) {
  const auto model = SensorModel::create(SensorSimParams::lab()).value();
  const double floor = model.thresholdReachFloorGrey();
  // Background 0.02 grey, noise 0.19 grey, threshold 2 (1.5 before rounding), 79 electrons a grey
  // level: 0.113 grey, 7.2 sigma of the read noise below the level.
  EXPECT_NEAR(floor, 0.113, 0.001);
}

TEST(SensorLabModel, TheTabulatedRenderIsTheExactIntegralAtRandomPositions) {
  // The lab preset's pixels (L-shape mirrored in y, its response map) and both PSF components,
  // at 200 random sub-pixel positions: every pixel within 5e-14 of the spot's energy of the integral
  // from std::erfc over that pixel's own perturbed area.
  const auto params = SensorSimParams::lab();
  const auto response =
      analysis::PixelResponse::lShape(params.pixel.fillFactor, params.pixel.lShapeAspect).value().mirroredY();
  analysis::Random random(11);
  const analysis::PixelWindow window{500, 500, 11, 11};
  std::vector<analysis::PixelPerturbation> map(121);
  for (int r = 0; r < 11; ++r) {
    for (int c = 0; c < 11; ++c)
      map[static_cast<std::size_t>(r * 11 + c)] = pixelMapEntry(params.map, 42, 500 + c, 500 + r).shape;
  }
  std::vector<double> grey(121);
  std::vector<double> one(1);
  double largest = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const bool coma = trial % 2 == 1;
    const double energy = 1000.0;
    const analysis::Spot spot{505.0 + random.uniform(-0.5, 0.5), 505.0 + random.uniform(-0.5, 0.5),
                              coma ? params.field.comaSigmaPx : params.pixel.sigmaPx, energy,
                              coma ? 0.0 : params.pixel.sigmaPx * random.uniform(0.9, 1.1)};
    ASSERT_TRUE(analysis::renderSpotPerturbed(spot, response, window, map, grey));
    for (int r = 0; r < 11; ++r) {
      for (int c = 0; c < 11; ++c) {
        const auto k = static_cast<std::size_t>(r * 11 + c);
        const auto own = response.perturbed(map[k].dxPx, map[k].dyPx, map[k].scale);
        ASSERT_TRUE(analysis::renderSpotDirect(spot, own, {500 + c, 500 + r, 1, 1}, one));
        largest = std::max(largest, std::abs(grey[k] - one[0]) / energy);
      }
    }
  }
  EXPECT_LT(largest, 5e-14);
}

TEST(SensorLabModel, BothAxesHaveLabSizedSCurvesAndCompensationLeavesANonSinePart) {
  // One seed, the centre scans only (the seed studies do the rest: docs/simulated-sensor.md).
  auto params = SensorSimParams::lab();
  const auto model = SensorModel::create(params).value();
  analysis::Random random(3);
  const auto x = testing::labScan(model, random, 0.0, 0.0, analysis::ScanAxis::Outer);
  const auto y = testing::labScan(model, random, 0.0, 0.0, analysis::ScanAxis::Inner);
  EXPECT_GT(x.extraction.errorStdPx, 0.035);
  EXPECT_LT(x.extraction.errorStdPx, 0.060);
  EXPECT_GT(y.extraction.errorStdPx, 0.035);
  EXPECT_LT(y.extraction.errorStdPx, 0.060);
  // The L cut at its high-x, low-y corner skews the area's x and y profiles opposite ways: the two
  // curves' phases differ (about -2.8 and +2.8 rad), where an L cut at a high-x, high-y corner
  // gives both the same phase.
  const auto fx = analysis::fitScurve(x.extraction).value().sine.model;
  const auto fy = analysis::fitScurve(y.extraction).value().sine.model;
  const double gap = std::remainder(fy.phaseRad - fx.phaseRad, 2.0 * std::numbers::pi);
  EXPECT_GT(std::abs(gap), 0.4) << "x phase " << fx.phaseRad << ", y phase " << fy.phaseRad;
  const double xAfter = testing::stdAfter(x.extraction, testing::centreModel(x.extraction));
  EXPECT_GT(xAfter, 0.012);  // the ideal sensor leaves 0.002 px
  EXPECT_GT(x.randomErrorPx, 0.0030);
  EXPECT_LT(x.randomErrorPx, 0.0045);
}

}  // namespace
}  // namespace sb::devices::sim
