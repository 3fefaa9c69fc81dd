#include "analysis/scurve_simulation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <vector>

namespace sb::analysis {
namespace {

constexpr double kPi = std::numbers::pi;

ScurveResult run(const ScurveOptions& o) {
  auto r = simulateScurve(o);
  EXPECT_TRUE(r.has_value()) << (r ? "" : r.error().message);
  return r ? *r : ScurveResult{};
}

double firstHarmonic(const ScurveResult& r) {
  return harmonic(integratedPeriod(r), 1)->amplitudePx;
}

// Higher-harmonic content: (|h2| + |h3|) / |h1|, a saw-tooth's signature (a saw-tooth has 0.83).
double higherHarmonicRatio(const ScurveResult& r) {
  const auto v = integratedPeriod(r);
  return (harmonic(v, 2)->amplitudePx + harmonic(v, 3)->amplitudePx) / harmonic(v, 1)->amplitudePx;
}

// Largest |delta - B|: the curve's peak excursion about the principal-point shift.
double peakExcursion(const ScurveResult& r) {
  double m = 0.0;
  for (const auto& p : r.points) m = std::max(m, std::fabs(p.integratedPx - r.model.offsetPx));
  return m;
}

std::string errorOf(const ScurveOptions& o) {
  auto r = simulateScurve(o);
  return r ? std::string() : r.error().message;
}

TEST(ScurveOptions, RefusedWithTheOptionsCommandLineName) {
  ScurveOptions o;
  o.sigmaPx = -1.0;
  EXPECT_EQ(errorOf(o), "--sigma must be > 0, got -1");
  EXPECT_EQ(simulateScurve(o).error().code, Errc::InvalidArgument);
  o = ScurveOptions{};
  o.fillFactor = 1.5;
  EXPECT_NE(errorOf(o).find("--fill-factor"), std::string::npos);
  o = ScurveOptions{};
  o.fillFactor = 0.0;
  EXPECT_NE(errorOf(o).find("--fill-factor"), std::string::npos);
  o = ScurveOptions{};
  o.windowSize = 4;
  EXPECT_NE(errorOf(o).find("--window"), std::string::npos);
  o.windowSize = -3;
  EXPECT_NE(errorOf(o).find("--window"), std::string::npos);
  o = ScurveOptions{};
  o.threshold = 2.0;
  EXPECT_EQ(errorOf(o), "--threshold needs --energy (grey levels are absolute)");
  o = ScurveOptions{};
  o.energy = -5.0;
  EXPECT_NE(errorOf(o).find("--energy"), std::string::npos);
  o = ScurveOptions{};
  o.noiseStdGrey = 0.2;
  EXPECT_NE(errorOf(o).find("--noise-std needs --energy"), std::string::npos);
  o.energy = 100.0;
  o.noiseStdGrey = -0.2;
  EXPECT_NE(errorOf(o).find("--noise-std must"), std::string::npos);
  o = ScurveOptions{};
  o.fullWellGrey = 255.0;
  EXPECT_NE(errorOf(o).find("--full-well"), std::string::npos);
  o.energy = 100.0;
  o.fullWellGrey = 0.0;
  EXPECT_NE(errorOf(o).find("--full-well"), std::string::npos);
  o = ScurveOptions{};
  o.quantise = true;
  EXPECT_NE(errorOf(o).find("--quantise"), std::string::npos);
  o = ScurveOptions{};
  o.side = SensitiveArea::Full;
  EXPECT_NE(errorOf(o).find("--fill-factor"), std::string::npos);
  o = ScurveOptions{};
  o.y0Px = std::nan("");
  EXPECT_NE(errorOf(o).find("--y0"), std::string::npos);
  o = ScurveOptions{};
  o.convention = ThresholdConvention::Subtract;
  EXPECT_NE(errorOf(o).find("--convention"), std::string::npos);
}

TEST(ScurveSimulation, DefaultIsTheAnalyticModelsOwnWorld) {
  const ScurveResult r = run(ScurveOptions{});  // Table 1: sigma 0.5, Right, FF 0.8
  ASSERT_EQ(r.points.size(), static_cast<std::size_t>(kScurvePoints));
  EXPECT_EQ(r.unusablePoints, 0);
  EXPECT_DOUBLE_EQ(r.points[50].x0Px, 1.0);
  EXPECT_LT(r.maxAbsDifferencePx, 5e-4);
  EXPECT_LT(r.model.amplitudePx, 0.0);
  EXPECT_GT(r.normalised.amplitudePx, 0.0);
  EXPECT_NEAR(r.normalised.phaseRad, 0.8 * kPi, 1e-12);
  EXPECT_GE(r.windowSize, 15);
  for (const auto& p : r.points) EXPECT_NEAR(p.analyticPx, r.model.at(p.x0Px), 1e-15);
  // Periodic: the 51st point repeats the first.
  EXPECT_NEAR(r.points[50].integratedPx, r.points[0].integratedPx, 1e-12);
}

TEST(Harmonic, RecoversAKnownSine) {
  // Built from a known answer: 0.03 sin(2 pi x - 2.56) + 0.01 sin(4 pi x + 1) - 0.1.
  std::vector<double> v;
  for (int i = 0; i < 50; ++i) {
    const double x = i / 50.0;
    v.push_back(0.03 * std::sin(2 * kPi * x - 2.56) + 0.01 * std::sin(4 * kPi * x + 1.0) - 0.1);
  }
  auto h1 = harmonic(v, 1);
  auto h2 = harmonic(v, 2);
  ASSERT_TRUE(h1 && h2);
  EXPECT_NEAR(h1->amplitudePx, 0.03, 1e-15);
  EXPECT_NEAR(h1->phaseRad, -2.56, 1e-13);
  EXPECT_NEAR(h2->amplitudePx, 0.01, 1e-15);
  EXPECT_NEAR(h2->phaseRad, 1.0, 1e-13);
  EXPECT_FALSE(harmonic(std::vector<double>{1.0, 2.0}, 1));
  EXPECT_FALSE(harmonic(v, 0));
  v[3] = std::nan("");
  EXPECT_FALSE(harmonic(v, 1));
}

TEST(ScurveSimulation, FirstHarmonicOfTheIntegratedCurveIsTheModel) {
  const ScurveResult r = run(ScurveOptions{});
  auto h = harmonic(integratedPeriod(r), 1);
  ASSERT_TRUE(h);
  EXPECT_NEAR(h->amplitudePx, r.normalised.amplitudePx, 2e-5);
  EXPECT_NEAR(h->phaseRad, r.normalised.phaseRad, 1e-2);
}

// Fig. 9: discretisation alone (full pixels), y0 = 0, noise-free, raw CoG, first harmonic.
TEST(PaperTrends, Fig9AmplitudeFallsAsSigmaGrows) {
  double previous = HUGE_VAL;
  const double expected[] = {0.0058465, 0.0022892, 0.0008121};  // measured, see docs/analysis-model.md
  int i = 0;
  for (double sigma : {0.45, 0.50, 0.55}) {
    ScurveOptions o;
    o.sigmaPx = sigma;
    o.side = SensitiveArea::Full;
    o.fillFactor = 1.0;
    const double a = firstHarmonic(run(o));
    EXPECT_LT(a, previous) << sigma;
    EXPECT_NEAR(a, expected[i++], 1e-7) << sigma;
    previous = a;
  }
}

// Fig. 10: FF 1.0 / 0.8 / 0.6 (Right side), sigma 0.5, y0 = 0: amplitude and phase follow eq. 15.
TEST(PaperTrends, Fig10FillFactorChangesAmplitudeAndPhaseAsEq15) {
  double previous = 0.0;
  for (double ff : {1.0, 0.8, 0.6}) {
    ScurveOptions o;
    o.fillFactor = ff;
    o.side = ff == 1.0 ? SensitiveArea::Full : SensitiveArea::Right;
    const ScurveResult r = run(o);
    auto h = harmonic(integratedPeriod(r), 1);
    ASSERT_TRUE(h);
    EXPECT_GT(h->amplitudePx, previous) << ff;  // smaller fill factor, larger error
    previous = h->amplitudePx;
    // eq. 15, normalised: phase -pi (1 - FF) + pi.
    const double expectedPhase = std::remainder(-kPi * (1.0 - ff) + kPi, 2 * kPi);
    EXPECT_NEAR(std::remainder(h->phaseRad - expectedPhase, 2 * kPi), 0.0, 0.01) << ff;
    EXPECT_NEAR(h->amplitudePx, std::fabs(r.model.amplitudePx), 1e-4) << ff;
    // The mean of the curve is B = -(1 - FF) / 2.
    double mean = 0.0;
    for (double v : integratedPeriod(r)) mean += v / 50.0;
    EXPECT_NEAR(mean, -(1.0 - ff) / 2.0, 1e-6) << ff;
  }
}

// Fig. 11: saturation. Photometry chosen (docs/analysis-model.md): E(m) = 400 * 10^(-0.4 (m - 4))
// grey, full well 255 grey, Table 1 spot, y0 = 0, raw CoG, no threshold: magnitude 4 just stays
// below the full well, magnitudes 3, 2, 1 clip the centre pixel.
TEST(PaperTrends, Fig11SaturationEnlargesTheCurveAndMakesItSawToothed) {
  ScurveOptions o;
  o.fullWellGrey = 255.0;
  o.energy = 400.0;
  const ScurveResult unsaturated = run(o);
  EXPECT_NEAR(peakExcursion(unsaturated), peakExcursion(run(ScurveOptions{})), 1e-12);
  const double baseExcursion = peakExcursion(unsaturated);
  const double baseRatio = higherHarmonicRatio(unsaturated);
  EXPECT_LT(baseRatio, 0.01);
  for (double mag : {3.0, 2.0, 1.0}) {
    o.energy = 400.0 * std::pow(10.0, -0.4 * (mag - 4.0));
    const ScurveResult r = run(o);
    EXPECT_GT(peakExcursion(r), 3.0 * baseExcursion) << "magnitude " << mag;
    EXPECT_GT(higherHarmonicRatio(r), 0.15) << "magnitude " << mag;
  }
}

// Fig. 12: threshold 2 grey, raw-grey CoG, Table 1 spot, y0 = 0, noise-free: the curve changes
// strongly and its first harmonic moves non-monotonically with the spot's energy.
TEST(PaperTrends, Fig12ThresholdChangesTheCurveNonMonotonicallyWithEnergy) {
  const double base = peakExcursion(run(ScurveOptions{}));
  std::vector<double> amplitudes;
  for (int e = 20; e <= 150; e += 10) {
    ScurveOptions o;
    o.energy = e;
    o.threshold = 2.0;
    const ScurveResult r = run(o);
    EXPECT_EQ(r.unusablePoints, 0);
    EXPECT_GT(peakExcursion(r), 3.0 * base) << "energy " << e;
    amplitudes.push_back(firstHarmonic(r));
  }
  const double lo = *std::min_element(amplitudes.begin(), amplitudes.end());
  const double hi = *std::max_element(amplitudes.begin(), amplitudes.end());
  EXPECT_NEAR(hi, 0.060, 0.005);  // at 20 grey
  EXPECT_LT(lo, 0.008);
  int turns = 0;
  for (std::size_t i = 1; i + 1 < amplitudes.size(); ++i)
    turns += (amplitudes[i] - amplitudes[i - 1]) * (amplitudes[i + 1] - amplitudes[i]) < 0.0;
  EXPECT_GE(turns, 3);  // measured: minima near 30 and 50 grey, maxima near 40 and 80-100 grey
  // Every spot's first harmonic stays within the paper's band's top.
  for (double a : amplitudes) EXPECT_LE(a, 0.065);
}

TEST(ScurveSimulation, NoiseIsSeededAndReproducible) {
  ScurveOptions o;
  o.energy = 100.0;
  o.noiseStdGrey = 0.2;
  o.backgroundGrey = 0.5;
  o.threshold = 2.0;
  o.quantise = true;
  o.seed = 17;
  const ScurveResult a = run(o);
  const ScurveResult b = run(o);
  o.seed = 18;
  const ScurveResult c = run(o);
  bool differs = false;
  for (int i = 0; i < kScurvePoints; ++i) {
    EXPECT_EQ(a.points[i].integratedPx, b.points[i].integratedPx);
    differs |= a.points[i].integratedPx != c.points[i].integratedPx;
  }
  EXPECT_TRUE(differs);
}

TEST(ScurveSimulation, UnusablePointsAreReportedNotNaN) {
  ScurveOptions o;
  o.energy = 1.0;
  o.threshold = 50.0;  // far above every pixel
  const ScurveResult r = run(o);
  EXPECT_EQ(r.unusablePoints, kScurvePoints);
  EXPECT_GE(r.notes.size(), static_cast<std::size_t>(kScurvePoints));
  for (const auto& p : r.points) {
    EXPECT_FALSE(p.usable);
    EXPECT_EQ(p.status, CentroidStatus::NoPixelAboveThreshold);
    EXPECT_EQ(p.integratedPx, 0.0);
  }
  EXPECT_EQ(r.maxAbsDifferencePx, 0.0);
}

TEST(ScurveSimulation, SmallWindowTruncates) {
  ScurveOptions o;
  o.windowSize = 3;
  const ScurveResult r = run(o);
  EXPECT_EQ(r.windowSize, 3);
  EXPECT_GT(r.maxAbsDifferencePx, 1e-3);  // truncation the analytic model ignores
}

}  // namespace
}  // namespace sb::analysis
