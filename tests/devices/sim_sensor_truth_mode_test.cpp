// The simulated sensor's known-answer test mode (CentroidMode::Truth): the star's centroid is the
// true image position plus seeded Gaussian noise of a chosen std, while the rendering (grey sum,
// peak, flags) and the random streams of the rendered mode stay as they are. The true position is
// checked against the pinhole formula written out here, not against the model's own geometry.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

#include "devices/sensor_codec.h"
#include "devices/sim/sensor_model.h"
#include "devices/sim/simulated_sensor.h"

namespace sb::devices::sim {
namespace {

using namespace std::chrono_literals;

class StillTruth final : public BenchTruth {
 public:
  FrameAngles angles;
  FrameAngles trueAngles(Nanos) const override { return angles; }
  StarLight starLight(Nanos) const override { return {true, 4.0, 560, 820}; }
};

double tanDeg(double deg) {
  return std::tan(deg * std::numbers::pi / 180.0);
}

// The ideal preset's optics (20 deg over 1024 px, principal point 511.5, no mounting rotation, no
// distortion): x = cx + f tan(outer) / cos(inner), y = cy + f tan(inner).
struct Pinhole {
  double x, y;
};
Pinhole idealImage(FrameAngles a) {
  const double f = 512.0 / tanDeg(10.0);
  return {511.5 + f * tanDeg(a.outerDeg) / std::cos(a.innerDeg * std::numbers::pi / 180.0),
          511.5 + f * tanDeg(a.innerDeg)};
}

SensorSimParams truthMode(double noisePx) {
  auto p = SensorSimParams::ideal();
  p.onBoard.centroidMode = CentroidMode::Truth;
  p.onBoard.truthNoisePx = noisePx;
  return p;
}

OnBoardResult expose(const SensorModel& model, analysis::Random& pixels, analysis::Random& truthNoise,
                     FrameAngles angles) {
  RenderedExposure exposure;
  OnBoardResult result;
  const ExposureSample sample{angles, {true, 4.0, 560, 820}};
  EXPECT_TRUE(model.renderExposure({&sample, 1}, model.params().timing.exposure, pixels, exposure));
  model.centroidOnBoard(exposure, result);
  model.applyCentroidMode(exposure, truthNoise, result);
  return result;
}

std::vector<StarList> starLists(const SensorSimParams& params, const BenchTruth& truth,
                                const SensorFaults& faults = {}) {
  auto sensor = SimulatedSensor::create(params, {}, truth, Nanos{0});
  EXPECT_TRUE(sensor.has_value()) << (sensor ? "" : sensor.error().message);
  if (!sensor) return {};
  EXPECT_TRUE((*sensor)->setFaults(faults));
  sensor_codec::FrameDecoder decoder;
  std::vector<ReceivedFrame> frames;
  std::vector<std::uint8_t> buffer;
  for (auto t = (*sensor)->nextOutputAt(); t && *t <= 2s; t = (*sensor)->nextOutputAt()) {
    buffer.clear();
    (*sensor)->produce(*t, buffer);
    decoder.feed(buffer, *t, frames);
  }
  std::vector<StarList> lists;
  for (const auto& f : frames) {
    if (const auto* list = std::get_if<StarList>(&f.frame)) lists.push_back(*list);
  }
  return lists;
}

TEST(SensorCentroidMode, NamesReadBackAndOthersAreRefused) {
  EXPECT_EQ(toString(CentroidMode::Rendered), "rendered");
  EXPECT_EQ(toString(CentroidMode::Truth), "truth");
  EXPECT_EQ(parseCentroidMode("rendered"), CentroidMode::Rendered);
  EXPECT_EQ(parseCentroidMode("truth"), CentroidMode::Truth);
  const auto bad = parseCentroidMode("model");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("'model'"), std::string::npos) << bad.error().message;
  EXPECT_EQ(SensorSimParams{}.onBoard.centroidMode, CentroidMode::Rendered);
}

TEST(SensorCentroidMode, ValidationRefusesBadNoiseByName) {
  EXPECT_TRUE(truthMode(0.0).validate());
  EXPECT_TRUE(truthMode(1.0).validate());
  for (const double noise : {-0.01, 1.5, std::nan("")}) {
    const auto ok = truthMode(noise).validate();
    ASSERT_FALSE(ok) << noise;
    EXPECT_NE(ok.error().message.find("onBoard.truthNoisePx"), std::string::npos) << ok.error().message;
  }
  auto rendered = SensorSimParams::ideal();
  rendered.onBoard.truthNoisePx = 0.01;
  const auto ok = rendered.validate();
  ASSERT_FALSE(ok);
  EXPECT_NE(ok.error().message.find("applies only to the truth centroid mode"), std::string::npos)
      << ok.error().message;
}

TEST(SensorCentroidMode, TruthModeReportsTheTrueImagePositionWhereRenderingHasAnSCurve) {
  const auto truth = SensorModel::create(truthMode(0.0));
  const auto rendered = SensorModel::create(SensorSimParams::ideal());
  ASSERT_TRUE(truth && rendered);
  analysis::Random pixels(11), noise(12), pixels2(11), noise2(12);
  double largestRenderedError = 0.0;
  // Sub-pixel positions across one pixel near the centre and a few across the field.
  std::vector<FrameAngles> positions;
  for (int i = 0; i < 10; ++i) positions.push_back({0.002 * i, 0.0});
  positions.push_back({7.5, -6.0});
  positions.push_back({-4.25, 8.0});
  for (const auto& angles : positions) {
    const Pinhole want = idealImage(angles);
    const auto t = expose(*truth, pixels, noise, angles);
    ASSERT_EQ(t.spots.size(), 1u);
    // Q16.16 on board: within half a step of the true position.
    EXPECT_NEAR(t.spots[0].record.xPx, want.x, 0.5 / 65536.0 + 1e-9) << angles.outerDeg;
    EXPECT_NEAR(t.spots[0].record.yPx, want.y, 0.5 / 65536.0 + 1e-9) << angles.innerDeg;
    const auto r = expose(*rendered, pixels2, noise2, angles);
    ASSERT_EQ(r.spots.size(), 1u);
    // The rendering itself is untouched: the same photometry from the same pixel noise.
    EXPECT_EQ(r.spots[0].record.greySum, t.spots[0].record.greySum);
    EXPECT_EQ(r.spots[0].record.peak, t.spots[0].record.peak);
    EXPECT_EQ(r.spots[0].record.flags, t.spots[0].record.flags);
    largestRenderedError = std::max(largestRenderedError, std::abs(r.spots[0].record.xPx - want.x));
  }
  // The rendered sensor's S-curve (B = 0.1 px with the ideal preset's left-side sensitive area).
  EXPECT_GT(largestRenderedError, 0.05);
}

TEST(SensorCentroidMode, TruthNoiseHasTheChosenStdAndIsSeeded) {
  constexpr double kSigma = 0.01;
  const auto model = SensorModel::create(truthMode(kSigma));
  ASSERT_TRUE(model);
  const FrameAngles angles{0.3, -0.2};
  const Pinhole want = idealImage(angles);
  constexpr int kN = 4000;
  analysis::Random pixels(5), noise(6);
  double sx = 0, sy = 0, sxx = 0, syy = 0;
  std::vector<double> first;
  for (int i = 0; i < kN; ++i) {
    const auto r = expose(*model, pixels, noise, angles);
    ASSERT_EQ(r.spots.size(), 1u);
    const double dx = r.spots[0].record.xPx - want.x, dy = r.spots[0].record.yPx - want.y;
    sx += dx;
    sy += dy;
    sxx += dx * dx;
    syy += dy * dy;
    if (i < 20) first.push_back(r.spots[0].record.xPx);
  }
  // Mean 0 within 4 standard errors; std within 4 of its standard errors (sigma / sqrt(2 n)).
  const double meanTolerance = 4.0 * kSigma / std::sqrt(kN);
  const double stdTolerance = 4.0 * kSigma / std::sqrt(2.0 * kN);
  EXPECT_NEAR(sx / kN, 0.0, meanTolerance);
  EXPECT_NEAR(sy / kN, 0.0, meanTolerance);
  EXPECT_NEAR(std::sqrt(sxx / kN), kSigma, stdTolerance);
  EXPECT_NEAR(std::sqrt(syy / kN), kSigma, stdTolerance);

  analysis::Random pixelsAgain(5), noiseAgain(6);
  for (const double x : first)
    EXPECT_EQ(expose(*model, pixelsAgain, noiseAgain, angles).spots[0].record.xPx, x);
}

TEST(SensorCentroidMode, TheSimulatedSensorSendsTheTruthAndKeepsTheRenderedModesStreams) {
  StillTruth truth;
  truth.angles = {0.05, -0.03};
  const Pinhole want = idealImage(truth.angles);
  const auto truthLists = starLists(truthMode(0.0), truth);
  const auto renderedLists = starLists(SensorSimParams::ideal(), truth);
  ASSERT_GE(truthLists.size(), 5u);
  ASSERT_EQ(truthLists.size(), renderedLists.size());
  for (std::size_t i = 0; i < truthLists.size(); ++i) {
    ASSERT_EQ(truthLists[i].stars.size(), 1u);
    ASSERT_EQ(renderedLists[i].stars.size(), 1u);
    const auto& t = truthLists[i].stars[0];
    const auto& r = renderedLists[i].stars[0];
    EXPECT_NEAR(t.xPx, want.x, 0.5 / 65536.0 + 1e-9);
    EXPECT_NEAR(t.yPx, want.y, 0.5 / 65536.0 + 1e-9);
    EXPECT_EQ(truthLists[i].frameCounter, renderedLists[i].frameCounter);
    EXPECT_EQ(t.greySum, r.greySum);
    EXPECT_EQ(t.peak, r.peak);
    EXPECT_NE(t.xPx, r.xPx);
  }
}

TEST(SensorCentroidMode, ASpuriousStarKeepsItsRenderedCentroid) {
  StillTruth truth;
  const Pinhole want = idealImage(truth.angles);
  SensorFaults faults;
  faults.spuriousStarProbability = 1.0;
  faults.spuriousStar = {-9.0, 6.0, 4.5};
  const auto lists = starLists(truthMode(0.0), truth, faults);
  ASSERT_FALSE(lists.empty());
  for (const auto& list : lists) {
    ASSERT_EQ(list.stars.size(), 2u);
    EXPECT_NEAR(list.stars[0].xPx, want.x, 0.5 / 65536.0 + 1e-9);
    EXPECT_NEAR(list.stars[0].yPx, want.y, 0.5 / 65536.0 + 1e-9);
    // The spurious one: rendered, so near but not exactly at its offset.
    EXPECT_NEAR(list.stars[1].xPx - want.x, -9.0, 0.25);
    EXPECT_NEAR(list.stars[1].yPx - want.y, 6.0, 0.25);
  }
}

}  // namespace
}  // namespace sb::devices::sim
