// The simulated star sensor: its model (photometry, optics, on-board centroiding), its byte stream
// (timing, counters, frames as the codec decodes them), fault injection, determinism, and the
// calibrated defaults against the paper's two measured figures. Truth comes from a small fake
// BenchTruth; every number checked is built from an independent formula in this file.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <numbers>
#include <vector>

#include "devices/sensor_codec.h"
#include "devices/sim/sensor_model.h"
#include "devices/sim/simulated_sensor.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

class FakeTruth final : public BenchTruth {
 public:
  FrameAngles angles;
  StarLight light{true, 4.0, 560, 820};
  std::function<FrameAngles(Nanos)> motion;  // overrides `angles` when set

  FrameAngles trueAngles(Nanos t) const override { return motion ? motion(t) : angles; }
  StarLight starLight(Nanos) const override { return light; }
};

// f = 512 / tan(10 deg) px: the paper's 20 deg field over 1024 pixels.
const double kFocalPx = 512.0 / std::tan(10.0 * std::numbers::pi / 180.0);

double tanDeg(double deg) {
  return std::tan(deg * std::numbers::pi / 180.0);
}

SensorSimParams noiseFree() {
  auto p = SensorSimParams::calibrated();
  p.noise.shotNoise = false;
  p.noise.backgroundStdGrey = 0.0;
  return p;
}

std::vector<ReceivedFrame> runUntil(SimulatedSensor& sensor, Nanos end, sensor_codec::FrameDecoder& decoder,
                                    std::vector<std::uint8_t>* bytes = nullptr) {
  std::vector<ReceivedFrame> frames;
  std::vector<std::uint8_t> buffer;
  for (auto t = sensor.nextOutputAt(); t && *t <= end; t = sensor.nextOutputAt()) {
    buffer.clear();
    sensor.produce(*t, buffer);
    if (bytes) bytes->insert(bytes->end(), buffer.begin(), buffer.end());
    decoder.feed(buffer, *t, frames);
  }
  return frames;
}

template <class T>
std::vector<T> framesOf(const std::vector<ReceivedFrame>& frames) {
  std::vector<T> out;
  for (const auto& f : frames) {
    if (const auto* v = std::get_if<T>(&f.frame)) out.push_back(*v);
  }
  return out;
}

std::unique_ptr<SimulatedSensor> makeSensor(const SensorSimParams& p, const BenchTruth& truth,
                                            SimulatedSensorOptions options = {}) {
  auto sensor = SimulatedSensor::create(p, options, truth, Nanos{0});
  EXPECT_TRUE(sensor.has_value()) << (sensor ? "" : sensor.error().message);
  return sensor ? std::move(*sensor) : nullptr;
}

// Mean on-board x/y of `n` exposures of the model at fixed angles.
struct MeanCentroid {
  double x = 0.0, y = 0.0, stdX = 0.0;
};
MeanCentroid measure(const SensorModel& model, analysis::Random& random, FrameAngles angles, int n,
                     StarLight light = {true, 4.0, 560, 820}) {
  RenderedExposure exposure;
  OnBoardResult result;
  double sx = 0, sy = 0, sxx = 0;
  for (int i = 0; i < n; ++i) {
    const ExposureSample sample{angles, light};
    EXPECT_TRUE(model.renderExposure({&sample, 1}, model.params().timing.exposure, random, exposure));
    model.centroidOnBoard(exposure, result);
    EXPECT_EQ(result.spots.size(), 1u);
    if (result.spots.empty()) return {};
    sx += result.spots[0].record.xPx;
    sy += result.spots[0].record.yPx;
    sxx += result.spots[0].record.xPx * result.spots[0].record.xPx;
  }
  const double mx = sx / n;
  return {mx, sy / n, n > 1 ? std::sqrt(std::max(0.0, (sxx - n * mx * mx) / (n - 1))) : 0.0};
}

// ---------------------------------------------------------------------------------------------
// Parameters

TEST(SensorSimParams, DefaultsAreValidAndBadValuesAreRefusedByName) {
  EXPECT_TRUE(SensorSimParams::calibrated().validate());
  EXPECT_TRUE(SensorSimParams::paperTable1().validate());

  auto p = SensorSimParams::calibrated();
  p.timing.frameRateHz = 60.0;
  ASSERT_FALSE(p.validate());
  EXPECT_NE(p.validate().error().message.find("frameRateHz"), std::string::npos);

  p = SensorSimParams::calibrated();
  p.timing.frameRateHz = 10.0;  // 100 ms period < 140 ms exposure
  ASSERT_FALSE(p.validate());
  EXPECT_NE(p.validate().error().message.find("exposure"), std::string::npos);

  p = SensorSimParams::calibrated();
  p.pixel.sigmaPx = std::nan("");
  ASSERT_FALSE(SensorModel::create(p));
  EXPECT_NE(SensorModel::create(p).error().message.find("sigmaPx"), std::string::npos);

  p = SensorSimParams::calibrated();
  p.pixel.fillFactor = 1.2;
  EXPECT_FALSE(SensorModel::create(p));

  p = SensorSimParams::calibrated();
  p.timing.outputLatency = 5ms;  // + 1 ms jitter breaks the ICD's 5 ms
  EXPECT_FALSE(p.validate());

  p = SensorSimParams::calibrated();
  p.onBoard.centroidWindowPx = 4;
  EXPECT_FALSE(p.validate());
}

TEST(SensorFaults, RefusesProbabilitiesOutsideZeroOne) {
  SensorFaults f;
  EXPECT_TRUE(f.validate());
  f.dropProbability = 1.5;
  EXPECT_FALSE(f.validate());
  f = {};
  f.starLostDuring.push_back({2s, 1s});
  EXPECT_FALSE(f.validate());
  f = {};
  f.spuriousStar.dxPx = 100.0;
  EXPECT_FALSE(f.validate());
}

// ---------------------------------------------------------------------------------------------
// Photometry

TEST(SensorModel, PhotometryFollowsMagnitudeBandAndGain) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  const auto e4 = model.signalElectrons(StarLight{true, 4.0, 560, 820}, 140000us);
  // A Vega-like magnitude-4 star through 40 mm, 0.94 and QE ~0.4 in 140 ms: a few 1e4 electrons.
  EXPECT_GT(e4, 2.0e4);
  EXPECT_LT(e4, 4.0e4);
  // Five magnitudes are a factor 100; time is linear.
  EXPECT_NEAR(model.signalElectrons(StarLight{true, 9.0, 560, 820}, 140000us) / e4, 0.01, 1e-12);
  EXPECT_NEAR(model.signalElectrons(StarLight{true, 4.0, 560, 820}, 70000us) / e4, 0.5, 1e-12);
  // Half the band gives less light, no overlap none, an unlit lamp none.
  EXPECT_LT(model.signalElectrons(StarLight{true, 4.0, 560, 690}, 140000us), e4);
  EXPECT_GT(model.signalElectrons(StarLight{true, 4.0, 560, 690}, 140000us), 0.4 * e4);
  EXPECT_EQ(model.signalElectrons(StarLight{true, 4.0, 400, 550}, 140000us), 0.0);
  EXPECT_EQ(model.signalElectrons(StarLight{false, 4.0, 560, 820}, 140000us), 0.0);
  // Table 1's gain 2.47 is the analogue gain: 50 ke- full well over 8 bits / 2.47.
  EXPECT_NEAR(model.electronsPerDn(), 50000.0 / 256.0 / 2.47, 1e-9);
  EXPECT_EQ(model.adcMaxDn(), 255);
}

TEST(SensorModel, PhotometryMatchesAnIndependentEstimate) {
  // Vega at V: 3.631e-11 W m^-2 nm^-1 at 545 nm = 9.96e7 photons s^-1 m^-2 nm^-1. Over the band the
  // photon density falls to ~0.45 of that at 800 nm and QE falls 0.5 -> 0.3: mean QE x density over
  // 260 nm is about 0.27 of (9.96e7 x 1.0), within 10 %.
  const double photonsV = 3.631e-11 / (6.62607e-34 * 2.99792458e8 / 545e-9);
  const double band = 260.0 * photonsV * 0.27;
  const double expected = band * std::pow(10.0, -1.6) * std::numbers::pi * 0.02 * 0.02 * 0.94 * 0.14;
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  EXPECT_NEAR(model.signalElectrons(StarLight{true, 4.0, 560, 820}, 140000us) / expected, 1.0, 0.10);
}

// ---------------------------------------------------------------------------------------------
// Rendering and on-board centroiding

TEST(SensorModel, CentreStarRendersOneSpotNearTheCentre) {
  const auto model = SensorModel::create(noiseFree()).value();
  analysis::Random random(1);
  RenderedExposure exposure;
  OnBoardResult result;
  const ExposureSample sample{{0.0, 0.0}, {true, 4.0, 560, 820}};
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure));
  EXPECT_TRUE(exposure.starOnDetector);
  EXPECT_DOUBLE_EQ(exposure.trueXPx, 511.5);
  EXPECT_DOUBLE_EQ(exposure.trueYPx, 511.5);
  // Only a small window around the spot is rendered.
  EXPECT_LE(exposure.window.width, 13);
  EXPECT_LE(exposure.window.height, 13);
  model.centroidOnBoard(exposure, result);
  ASSERT_EQ(result.spots.size(), 1u);
  const auto& r = result.spots[0].record;
  // x: the left-side sensitive area's offset B = +(1 - FF)/2 = 0.1 px plus the S-curve (<= 0.08 px);
  // y: the sensitive area spans the full height, so the S-curve alone.
  EXPECT_NEAR(r.xPx, 511.5 + 0.1, 0.08);
  EXPECT_NEAR(r.yPx, 511.5, 0.08);
  // The fill factor keeps ~0.8 of the star's grey; the threshold drops only the faint wings.
  const double energy = model.signalElectrons(sample.light, 140000us) / model.electronsPerDn();
  EXPECT_NEAR(r.greySum, 0.8 * energy, 0.06 * energy);
  EXPECT_GE(r.pixelCount, 4);
  EXPECT_LE(r.pixelCount, 25);
  EXPECT_EQ(r.flags, 0);
  // The on-board value sits on the wire's Q16.16 grid.
  EXPECT_EQ(r.xPx * 65536.0, std::round(r.xPx * 65536.0));
}

TEST(SensorModel, OnBoardCentroidIsTheRawCentreOfGravityOfThe5x5AboveThreshold) {
  auto p = SensorSimParams::calibrated();
  const auto model = SensorModel::create(p).value();
  analysis::Random random(7);
  RenderedExposure exposure;
  OnBoardResult result;
  const ExposureSample sample{{0.0031, -0.0017}, {true, 4.0, 560, 820}};
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure));
  model.centroidOnBoard(exposure, result);
  ASSERT_EQ(result.spots.size(), 1u);
  const auto& spot = result.spots[0];
  const auto& w = exposure.window;
  double sw = 0, sx = 0, sy = 0;
  int count = 0, peak = 0;
  for (int r = spot.peakRow - 2; r <= spot.peakRow + 2; ++r) {
    for (int c = spot.peakCol - 2; c <= spot.peakCol + 2; ++c) {
      const int g = exposure.grey[static_cast<std::size_t>((r - w.row0) * w.width + (c - w.col0))];
      peak = std::max(peak, g);
      if (g < 2) continue;
      sw += g;
      sx += g * c;
      sy += g * r;
      ++count;
    }
  }
  EXPECT_NEAR(spot.record.xPx, sx / sw, 1.0 / 65536.0);
  EXPECT_NEAR(spot.record.yPx, sy / sw, 1.0 / 65536.0);
  EXPECT_EQ(spot.record.greySum, static_cast<std::uint32_t>(sw));
  EXPECT_EQ(spot.record.pixelCount, count);
  EXPECT_EQ(spot.record.peak, peak);
}

TEST(SensorModel, BrightStarSaturatesAndIsFlagged) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  analysis::Random random(3);
  RenderedExposure exposure;
  OnBoardResult result;
  const ExposureSample sample{{0.0, 0.0}, {true, 1.0, 560, 820}};
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure));
  model.centroidOnBoard(exposure, result);
  ASSERT_EQ(result.spots.size(), 1u);
  EXPECT_EQ(result.spots[0].record.peak, 255);
  EXPECT_TRUE(result.spots[0].record.flags & star_flags::kSaturated);
}

TEST(SensorModel, StarOffTheDetectorOrUnlitGivesNoSpot) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  analysis::Random random(3);
  RenderedExposure exposure;
  OnBoardResult result;
  ExposureSample sample{{15.0, 0.0}, {true, 4.0, 560, 820}};  // 15 deg: beyond the 10 deg half field
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure));
  model.centroidOnBoard(exposure, result);
  EXPECT_TRUE(result.spots.empty());
  EXPECT_FALSE(exposure.starOnDetector);
  sample = ExposureSample{{0.0, 0.0}, {false, 4.0, 560, 820}};
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure));
  model.centroidOnBoard(exposure, result);
  EXPECT_TRUE(result.spots.empty());
}

TEST(SensorModel, StarAtTheDetectorEdgeTouchesTheWindowEdge) {
  const auto model = SensorModel::create(noiseFree()).value();
  analysis::Random random(3);
  RenderedExposure exposure;
  OnBoardResult result;
  // Outer angle that images the star on column 0.6: f tan(a) = 0.6 - 511.5.
  const double outer = std::atan((0.6 - 511.5) / kFocalPx) * 180.0 / std::numbers::pi;
  const ExposureSample sample{{outer, 0.0}, {true, 4.0, 560, 820}};
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure));
  model.centroidOnBoard(exposure, result);
  ASSERT_EQ(result.spots.size(), 1u);
  EXPECT_EQ(exposure.window.col0, 0);
  EXPECT_TRUE(result.spots[0].record.flags & star_flags::kTouchesWindowEdge);
}

TEST(SensorModel, NonFiniteTruthIsRefusedWithAMessage) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  analysis::Random random(3);
  RenderedExposure exposure;
  const ExposureSample sample{{std::nan(""), 0.0}, {true, 4.0, 560, 820}};
  const auto status = model.renderExposure({&sample, 1}, 140000us, random, exposure);
  ASSERT_FALSE(status);
  EXPECT_NE(status.error().message.find("not finite"), std::string::npos);
  EXPECT_FALSE(model.renderExposure({}, 140000us, random, exposure));
}

TEST(SensorModel, CloseSecondSpotIsBlendedFarOneIsSeparate) {
  const auto model = SensorModel::create(noiseFree()).value();
  analysis::Random random(3);
  RenderedExposure exposure;
  OnBoardResult result;
  const ExposureSample sample{{0.0, 0.0}, {true, 4.0, 560, 820}};
  const ExtraSpot close{2.0, 0.0, 4.5};
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure, {&close, 1}));
  model.centroidOnBoard(exposure, result);
  ASSERT_EQ(result.spots.size(), 1u);
  EXPECT_TRUE(result.spots[0].record.flags & star_flags::kBlended);

  const ExtraSpot far{12.0, -7.0, 5.0};
  ASSERT_TRUE(model.renderExposure({&sample, 1}, 140000us, random, exposure, {&far, 1}));
  model.centroidOnBoard(exposure, result);
  ASSERT_EQ(result.spots.size(), 2u);
  EXPECT_EQ(result.spots[0].record.flags & star_flags::kBlended, 0);
  EXPECT_NEAR(result.spots[1].record.xPx - result.spots[0].record.xPx, 12.0, 0.25);
  EXPECT_NEAR(result.spots[1].record.yPx - result.spots[0].record.yPx, -7.0, 0.25);
  // One magnitude fainter: 10^-0.4 of the grey.
  EXPECT_NEAR(static_cast<double>(result.spots[1].record.greySum) / result.spots[0].record.greySum,
              std::pow(10.0, -0.4), 0.05);
}

TEST(SensorModel, StarMovingDuringTheExposureSmears) {
  const auto model = SensorModel::create(noiseFree()).value();
  analysis::Random random(3);
  RenderedExposure exposure;
  OnBoardResult staticResult, movingResult;
  const double pxDeg = std::atan(1.0 / kFocalPx) * 180.0 / std::numbers::pi;
  std::vector<ExposureSample> samples;
  for (int i = 0; i < 5; ++i)  // 2.4 px of travel in x, centred on column 515.3
    samples.push_back({{(3.8 + (i - 2) * 0.6) * pxDeg, 0.0}, {true, 4.0, 560, 820}});
  ASSERT_TRUE(model.renderExposure(samples, 140000us, random, exposure));
  model.centroidOnBoard(exposure, movingResult);
  const ExposureSample still{{3.8 * pxDeg, 0.0}, {true, 4.0, 560, 820}};
  ASSERT_TRUE(model.renderExposure({&still, 1}, 140000us, random, exposure));
  model.centroidOnBoard(exposure, staticResult);
  ASSERT_EQ(movingResult.spots.size(), 1u);
  ASSERT_EQ(staticResult.spots.size(), 1u);
  EXPECT_NEAR(movingResult.spots[0].record.xPx, 515.3, 0.1);
  EXPECT_GT(movingResult.spots[0].record.pixelCount, staticResult.spots[0].record.pixelCount);
  EXPECT_LT(movingResult.spots[0].record.peak, staticResult.spots[0].record.peak);
}

// A commanded step moves the centroid by what the optics give: x = cx + f tan(outer),
// y = cy + f tan(inner) at outer = 0. Whole-pixel steps keep the sub-pixel phase, so the S-curve
// cancels in the difference; the mean of 20 exposures leaves ~0.001 px of noise.
TEST(SensorModel, OuterStepMovesXInnerStepMovesYByTheOpticsAmount) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  analysis::Random random(11);
  const double outer3px = std::atan(3.0 / kFocalPx) * 180.0 / std::numbers::pi;
  const auto base = measure(model, random, {0.0, 0.0}, 20);
  const auto stepX = measure(model, random, {outer3px, 0.0}, 20);
  const auto stepY = measure(model, random, {0.0, outer3px}, 20);
  EXPECT_NEAR(stepX.x - base.x, 3.0, 0.004);
  EXPECT_NEAR(stepX.y - base.y, 0.0, 0.004);
  EXPECT_NEAR(stepY.y - base.y, 3.0, 0.004);
  EXPECT_NEAR(stepY.x - base.x, 0.0, 0.004);
  // The paper's 0.0004 deg step: 0.0203 px at the centre, on the true position.
  const double expected = kFocalPx * tanDeg(0.0004);
  EXPECT_NEAR(expected, 0.0203, 0.0001);
  const auto p0 = model.truePosition({0.0, 0.0}).value();
  const auto p1 = model.truePosition({0.0004, 0.0}).value();
  const auto p2 = model.truePosition({0.0, 0.0004}).value();
  EXPECT_NEAR(p1.xPx - p0.xPx, expected, 1e-9);
  EXPECT_NEAR(p1.yPx - p0.yPx, 0.0, 1e-9);
  EXPECT_NEAR(p2.yPx - p0.yPx, expected, 1e-9);
  // Off axis the plate scale grows as sec^2: at 8 deg the same step is 1/cos^2(8 deg) larger.
  const auto q0 = model.truePosition({8.0, 0.0}).value();
  const auto q1 = model.truePosition({8.0004, 0.0}).value();
  EXPECT_NEAR(q1.xPx - q0.xPx, kFocalPx * (tanDeg(8.0004) - tanDeg(8.0)), 1e-7);
}

// ---------------------------------------------------------------------------------------------
// The paper's measured figures, reproduced by the calibrated defaults.

struct ScanFigures {
  double sCurveStdPx = 0.0;    // std of (mean centroid - linear fit) over the scan
  double randomErrorPx = 0.0;  // mean over positions of the std of the samples
};

ScanFigures centreScan(const SensorSimParams& params, std::uint64_t seed) {
  const auto model = SensorModel::create(params).value();
  analysis::Random random(seed);
  constexpr int kPositions = 150, kSamples = 20;
  std::vector<double> means(kPositions);
  double stdSum = 0.0;
  for (int i = 0; i < kPositions; ++i) {
    const auto m = measure(model, random, {i * 0.0004, 0.0}, kSamples);
    means[i] = m.x;
    stdSum += m.stdX;
  }
  // Least-squares line through (i, mean): the true positions as the paper estimates them.
  double si = 0, sm = 0, sii = 0, sim = 0;
  for (int i = 0; i < kPositions; ++i) {
    si += i;
    sm += means[i];
    sii += 1.0 * i * i;
    sim += i * means[i];
  }
  const double slope = (kPositions * sim - si * sm) / (kPositions * sii - si * si);
  const double icpt = (sm - slope * si) / kPositions;
  double ss = 0.0;
  for (int i = 0; i < kPositions; ++i) ss += std::pow(means[i] - (icpt + slope * i), 2);
  return {std::sqrt(ss / kPositions), stdSum / kPositions};
}

TEST(SensorModelPaper, CalibratedDefaultsReproduceTheCentreSCurveStd) {
  const auto figures = centreScan(SensorSimParams::calibrated(), 2013);
  RecordProperty("sCurveStdPx", std::to_string(figures.sCurveStdPx));
  RecordProperty("randomErrorPx", std::to_string(figures.randomErrorPx));
  EXPECT_NEAR(figures.sCurveStdPx, 0.048, 0.006);
  EXPECT_NEAR(figures.randomErrorPx, 0.0036, 0.0008);
}

TEST(SensorModelPaper, CalibratedDefaultsReproduceTheRandomErrorOverTheField) {
  const auto model = SensorModel::create(SensorSimParams::calibrated()).value();
  analysis::Random random(849);
  double stdSum = 0.0;
  for (int p = 0; p < 100; ++p) {
    const FrameAngles angles{random.uniform(-8.0, 8.0), random.uniform(-8.0, 8.0)};
    stdSum += measure(model, random, angles, 20).stdX;
  }
  EXPECT_NEAR(stdSum / 100.0, 0.0036, 0.0008);
}

TEST(SensorModelPaper, Table1AsPrintedGivesAFarSmallerSCurve) {
  // Why the defaults differ from Table 1: sigma 0.5 px gives an S-curve several times below the lab's.
  // The window-edge refusal (below) is lifted here to measure the truncated spot's figures.
  auto p = SensorSimParams::paperTable1();
  p.onBoard.designMagnitude.reset();
  const auto figures = centreScan(p, 2013);
  EXPECT_LT(figures.sCurveStdPx, 0.02);
}

TEST(SensorModelPaper, Table1AsPrintedIsRefusedBecauseTheWindowCutsTheDesignStar) {
  const auto model = SensorModel::create(SensorSimParams::paperTable1());
  ASSERT_FALSE(model);
  EXPECT_THAT(model.error().message, ::testing::HasSubstr("centroid window cuts the design star"));
  EXPECT_THAT(model.error().message, ::testing::HasSubstr("magnitude 4"));
  // A 7 x 7 window holds it.
  auto p = SensorSimParams::paperTable1();
  p.onBoard.centroidWindowPx = 7;
  EXPECT_TRUE(SensorModel::create(p));
  // The ideal and lab presets pass.
  EXPECT_TRUE(SensorModel::create(SensorSimParams::ideal()));
  EXPECT_TRUE(SensorModel::create(SensorSimParams::lab()));
}

// ---------------------------------------------------------------------------------------------
// The byte stream

TEST(SimulatedSensor, StarListsFollowTheFrameRateAndLeaveWithin5msOfTheExposureEnd) {
  FakeTruth truth;
  auto p = SensorSimParams::calibrated();
  p.timing.clockDriftPpm = 0.0;
  auto sensor = makeSensor(p, truth);
  ASSERT_TRUE(sensor);
  sensor_codec::FrameDecoder decoder;
  const auto frames = runUntil(*sensor, 3s, decoder);
  EXPECT_EQ(decoder.counters().crcErrors, 0u);
  EXPECT_EQ(decoder.counters().malformed, 0u);

  std::vector<const ReceivedFrame*> lists;
  for (const auto& f : frames)
    if (std::holds_alternative<StarList>(f.frame)) lists.push_back(&f);
  // 5 Hz over 3 s: 15 exposures end (and 14 or 15 are out by 3 s).
  EXPECT_GE(lists.size(), 14u);
  EXPECT_LE(lists.size(), 15u);
  const Nanos offset = p.timing.powerUpOffset;
  for (std::size_t i = 0; i < lists.size(); ++i) {
    const auto& list = std::get<StarList>(lists[i]->frame);
    EXPECT_EQ(list.exposureUs, 140000u);
    ASSERT_EQ(list.stars.size(), 1u);
    if (i > 0) {
      const auto& prev = std::get<StarList>(lists[i - 1]->frame);
      EXPECT_EQ(list.frameCounter, prev.frameCounter + 1);
      EXPECT_EQ(list.exposureMidUs - prev.exposureMidUs, 200000u);
    }
    // Exposure end on the host clock (no drift): mid + half the exposure - the power-up offset.
    const Nanos endHost = Nanos{static_cast<Nanos::rep>(list.exposureMidUs) * 1000 + 70ms / 1ns} - offset;
    EXPECT_GE(lists[i]->arrivedAt, endHost);
    EXPECT_LE(lists[i]->arrivedAt, endHost + 5ms);
  }
  // The counter is the exposure index since power-up: 37 s at 5 Hz before host time 0.
  EXPECT_EQ(std::get<StarList>(lists[0]->frame).frameCounter, 185u);

  const auto health = framesOf<HealthFrame>(frames);
  ASSERT_EQ(health.size(), 4u);  // sensor seconds 37 (host time 0), 38, 39 and 40
  for (std::size_t i = 1; i < health.size(); ++i)
    EXPECT_EQ(health[i].sensorTimeUs - health[i - 1].sensorTimeUs, 1000000u);
  EXPECT_EQ(health[0].sensorTimeUs % 1000000u, 0u);
  EXPECT_NEAR(health[0].temperatureCentiC, 2400, 5);
  EXPECT_EQ(health[0].framesDroppedOnBoard, 0u);
}

TEST(SimulatedSensor, ClockDriftStretchesTheHostSideSpacing) {
  FakeTruth truth;
  auto p = SensorSimParams::calibrated();
  p.timing.clockDriftPpm = 50.0;
  p.timing.outputJitterMax = Nanos{0};
  auto sensor = makeSensor(p, truth);
  ASSERT_TRUE(sensor);
  sensor_codec::FrameDecoder decoder;
  const auto frames = runUntil(*sensor, 20s, decoder);
  std::vector<Nanos> arrivals;
  for (const auto& f : frames)
    if (std::holds_alternative<StarList>(f.frame)) arrivals.push_back(f.arrivedAt);
  ASSERT_GE(arrivals.size(), 90u);
  // A sensor clock fast by 50 ppm makes its 200 ms period 200 ms / (1 + 50e-6) on the host.
  const double spacing = static_cast<double>((arrivals.back() - arrivals.front()).count()) /
                         static_cast<double>(arrivals.size() - 1);
  EXPECT_NEAR(spacing, 200e6 / (1.0 + 50e-6), 2.0);
  EXPECT_EQ(sensor->sensorTimeUs(Nanos{0}), 37000000u);
  EXPECT_EQ(sensor->sensorTimeUs(1000s), 37000000u + 1000050000u);
}

TEST(SimulatedSensor, BytesDecodeToTheExpectedStar) {
  FakeTruth truth;
  truth.angles = {0.05, -0.03};
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth);
  ASSERT_TRUE(sensor);
  sensor_codec::FrameDecoder decoder;
  const auto lists = framesOf<StarList>(runUntil(*sensor, 1s, decoder));
  ASSERT_FALSE(lists.empty());
  // u = Rx(inner)^T Ry(outer)^T z = (-sin o, sin i cos o, cos i cos o):
  // x = cx + f tan(outer) / cos(inner), y = cy + f tan(inner).
  const double x = 511.5 + kFocalPx * tanDeg(0.05) / std::cos(-0.03 * std::numbers::pi / 180.0);
  const double y = 511.5 + kFocalPx * tanDeg(-0.03);
  EXPECT_NEAR(sensor->lastExposure().trueXPx, x, 1e-6);
  EXPECT_NEAR(sensor->lastExposure().trueYPx, y, 1e-6);
  for (const auto& list : lists) {
    ASSERT_EQ(list.stars.size(), 1u);
    EXPECT_NEAR(list.stars[0].xPx, x + 0.1, 0.09);  // B = 0.1 px, S-curve and noise as above
    EXPECT_NEAR(list.stars[0].yPx, y, 0.09);
    EXPECT_EQ(list.status, 0);
  }
  EXPECT_EQ(sensor->counters().starListsSent, lists.size());
}

TEST(SimulatedSensor, TestModeSendsEachStarsWindowAfterItsStarList) {
  FakeTruth truth;
  SimulatedSensorOptions options;
  options.testMode = true;
  options.windowSidePx = 7;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth, options);
  ASSERT_TRUE(sensor);
  sensor_codec::FrameDecoder decoder;
  const auto frames = runUntil(*sensor, 1s, decoder);
  int windows = 0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto* win = std::get_if<StarWindow>(&frames[i].frame);
    if (!win) continue;
    ++windows;
    ASSERT_GT(i, 0u);
    const auto* list = std::get_if<StarList>(&frames[i - 1].frame);
    ASSERT_NE(list, nullptr) << "a window follows its star list";
    EXPECT_EQ(win->frameCounter, list->frameCounter);
    EXPECT_EQ(win->starIndex, 0);
    ASSERT_EQ(win->width, 7);
    ASSERT_EQ(win->height, 7);
    // The host can recompute the on-board centroid from the raw pixels: the centre 5 x 5, >= 2.
    double sw = 0, sx = 0;
    for (int r = 1; r < 6; ++r) {
      for (int c = 1; c < 6; ++c) {
        const double g = win->grey[static_cast<std::size_t>(r * 7 + c)];
        if (g >= 2) {
          sw += g;
          sx += g * (win->col0 + c);
        }
      }
    }
    EXPECT_NEAR(list->stars[0].xPx, sx / sw, 1.0 / 65536.0);
  }
  EXPECT_GE(windows, 4);
}

TEST(SimulatedSensor, StarLostGivesEmptyListsInItsTimeRange) {
  FakeTruth truth;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth);
  ASSERT_TRUE(sensor);
  SensorFaults faults;
  faults.starLostDuring.push_back({1s, 2s});
  ASSERT_TRUE(sensor->setFaults(faults));
  sensor_codec::FrameDecoder decoder;
  const auto frames = runUntil(*sensor, 3s, decoder);
  int empty = 0, full = 0;
  for (const auto& f : frames) {
    const auto* list = std::get_if<StarList>(&f.frame);
    if (!list) continue;
    (list->stars.empty() ? empty : full)++;
    // Mid-exposure at host t: empty exactly inside [1 s, 2 s).
    if (f.arrivedAt > 1100ms && f.arrivedAt < 2000ms) {
      EXPECT_TRUE(list->stars.empty());
    }
    if (f.arrivedAt > 2100ms || f.arrivedAt < 1000ms) {
      EXPECT_EQ(list->stars.size(), 1u);
    }
  }
  EXPECT_EQ(empty, 5);
  EXPECT_GE(full, 9);
}

TEST(SimulatedSensor, StarLostWithProbabilityOneEmptiesEveryList) {
  FakeTruth truth;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth);
  ASSERT_TRUE(sensor);
  SensorFaults faults;
  faults.starLostProbability = 1.0;
  ASSERT_TRUE(sensor->setFaults(faults));
  sensor_codec::FrameDecoder decoder;
  const auto lists = framesOf<StarList>(runUntil(*sensor, 2s, decoder));
  ASSERT_GE(lists.size(), 9u);
  for (const auto& list : lists) EXPECT_TRUE(list.stars.empty());
  for (std::size_t i = 1; i < lists.size(); ++i)
    EXPECT_EQ(lists[i].frameCounter, lists[i - 1].frameCounter + 1);
}

TEST(SimulatedSensor, SpuriousSecondStarAppearsAtItsOffset) {
  FakeTruth truth;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth);
  ASSERT_TRUE(sensor);
  SensorFaults faults;
  faults.spuriousStarProbability = 1.0;
  faults.spuriousStar = {-9.0, 6.0, 4.5};
  ASSERT_TRUE(sensor->setFaults(faults));
  sensor_codec::FrameDecoder decoder;
  const auto lists = framesOf<StarList>(runUntil(*sensor, 1s, decoder));
  ASSERT_FALSE(lists.empty());
  for (const auto& list : lists) {
    ASSERT_EQ(list.stars.size(), 2u);
    EXPECT_GT(list.stars[0].greySum, list.stars[1].greySum);  // brightest first
    EXPECT_NEAR(list.stars[1].xPx - list.stars[0].xPx, -9.0, 0.25);
    EXPECT_NEAR(list.stars[1].yPx - list.stars[0].yPx, 6.0, 0.25);
  }
}

TEST(SimulatedSensor, DroppedFramesJumpTheCounterAndAreCountedOnBoard) {
  FakeTruth truth;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth);
  ASSERT_TRUE(sensor);
  SensorFaults faults;
  faults.dropDuring.push_back({1s, 1500ms});  // mid-exposure times 1.07, 1.27, 1.47 s
  ASSERT_TRUE(sensor->setFaults(faults));
  sensor_codec::FrameDecoder decoder;
  const auto frames = runUntil(*sensor, 3500ms, decoder);
  const auto lists = framesOf<StarList>(frames);
  int jumps = 0;
  for (std::size_t i = 1; i < lists.size(); ++i) {
    const auto step = lists[i].frameCounter - lists[i - 1].frameCounter;
    if (step != 1) {
      EXPECT_EQ(step, 4u);
      ++jumps;
    }
  }
  EXPECT_EQ(jumps, 1);
  EXPECT_EQ(sensor->counters().framesDroppedOnBoard, 3u);
  const auto health = framesOf<HealthFrame>(frames);
  ASSERT_FALSE(health.empty());
  EXPECT_EQ(health.back().framesDroppedOnBoard, 3u);
}

TEST(SimulatedSensor, SameSeedSameBytesOtherSeedOtherBytes) {
  FakeTruth truth;
  truth.motion = [](Nanos t) { return FrameAngles{1e-3 * std::chrono::duration<double>(t).count(), 0.01}; };
  auto run = [&](std::uint64_t seed) {
    auto p = SensorSimParams::calibrated();
    p.seed = seed;
    SimulatedSensorOptions options;
    options.testMode = true;
    auto sensor = makeSensor(p, truth, options);
    SensorFaults faults;
    faults.dropProbability = 0.2;
    faults.spuriousStarProbability = 0.3;
    EXPECT_TRUE(sensor->setFaults(faults));
    sensor_codec::FrameDecoder decoder;
    std::vector<std::uint8_t> bytes;
    runUntil(*sensor, 4s, decoder, &bytes);
    return bytes;
  };
  const auto a = run(5);
  const auto b = run(5);
  const auto c = run(6);
  EXPECT_GT(a.size(), 1000u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
}

TEST(SimulatedSensor, LinkResetLosesTheFramesDueWhileTheLinkWasDown) {
  FakeTruth truth;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth);
  ASSERT_TRUE(sensor);
  sensor_codec::FrameDecoder decoder;
  const auto before = framesOf<StarList>(runUntil(*sensor, 1s, decoder));
  ASSERT_FALSE(before.empty());
  sensor->linkReset(3s);
  const auto after = framesOf<StarList>(runUntil(*sensor, 4s, decoder));
  ASSERT_FALSE(after.empty());
  // About 2 s of exposures (10) were taken but went nowhere; they are not on-board drops.
  EXPECT_GE(after.front().frameCounter - before.back().frameCounter, 10u);
  EXPECT_EQ(sensor->counters().framesDroppedOnBoard, 0u);
}

TEST(SimulatedSensor, UnthrottledModeEmitsABurstPerCall) {
  FakeTruth truth;
  SimulatedSensorOptions options;
  options.unthrottled = true;
  options.unthrottledBurst = 100;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth, options);
  ASSERT_TRUE(sensor);
  EXPECT_EQ(sensor->nextOutputAt(), Nanos{0});
  std::vector<std::uint8_t> bytes;
  sensor->produce(Nanos{0}, bytes);
  sensor_codec::FrameDecoder decoder;
  const auto lists = framesOf<StarList>(decoder.feed(bytes, Nanos{0}));
  ASSERT_EQ(lists.size(), 100u);
  for (std::size_t i = 1; i < lists.size(); ++i) {
    EXPECT_EQ(lists[i].frameCounter, lists[i - 1].frameCounter + 1);
    EXPECT_EQ(lists[i].exposureMidUs - lists[i - 1].exposureMidUs, 140000u);
    EXPECT_EQ(lists[i].stars.size(), 1u);
  }
}

TEST(SimulatedSensor, UnimageableTruthGivesEmptyListsNotACrash) {
  FakeTruth truth;
  truth.angles = {std::nan(""), 0.0};
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth);
  ASSERT_TRUE(sensor);
  sensor_codec::FrameDecoder decoder;
  const auto lists = framesOf<StarList>(runUntil(*sensor, 1s, decoder));
  ASSERT_FALSE(lists.empty());
  for (const auto& list : lists) EXPECT_TRUE(list.stars.empty());
}

TEST(SimulatedSensor, ForcedStatusAndOverTemperatureShowInTheStatusWord) {
  FakeTruth truth;
  SimulatedSensorOptions options;
  options.temperatureC = 50.0;
  auto sensor = makeSensor(SensorSimParams::calibrated(), truth, options);
  ASSERT_TRUE(sensor);
  SensorFaults faults;
  faults.forcedStatus = sensor_status::kStrayLight;
  ASSERT_TRUE(sensor->setFaults(faults));
  sensor_codec::FrameDecoder decoder;
  const auto frames = runUntil(*sensor, 1500ms, decoder);
  const auto lists = framesOf<StarList>(frames);
  const auto health = framesOf<HealthFrame>(frames);
  ASSERT_FALSE(lists.empty());
  ASSERT_FALSE(health.empty());
  EXPECT_EQ(lists[0].status, sensor_status::kStrayLight | sensor_status::kOverTemperature);
  EXPECT_EQ(health[0].status, sensor_status::kStrayLight | sensor_status::kOverTemperature);
  EXPECT_NEAR(health[0].temperatureCentiC, 5000, 5);
}

TEST(SimulatedSensor, RefusesBadOptions) {
  FakeTruth truth;
  SimulatedSensorOptions options;
  options.windowSidePx = 16;
  auto sensor = SimulatedSensor::create(SensorSimParams::calibrated(), options, truth, Nanos{0});
  ASSERT_FALSE(sensor);
  EXPECT_NE(sensor.error().message.find("windowSidePx"), std::string::npos);
}

}  // namespace
}  // namespace sb::devices::sim
