#include "analysis/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <vector>

#include "analysis/random.h"
#include "analysis/star_accuracy.h"

namespace sb::analysis {
namespace {

// Every optics key of [sensor.sim.optics] away from its default.
BenchGeometryParams chosenTruth() {
  BenchGeometryParams t = BenchGeometryParams::paperDefaults();
  t.focalPx += 3.0;
  t.principalXPx += 2.0;
  t.principalYPx -= 1.5;
  t.distortion.k1 = 0.02;
  t.mountXDeg = 0.05;
  t.mountYDeg = -0.04;
  t.mountZDeg = 0.3;
  t.collimatorAzimuthDeg = 0.03;
  t.collimatorElevationDeg = -0.02;
  return t;
}

std::vector<GridRecord> paperGrid(const BenchGeometryParams& truth) {
  const auto geometry = BenchGeometry::create(truth);
  EXPECT_TRUE(geometry);
  const auto grid = squareGrid(8.0, 2.0);
  EXPECT_TRUE(grid);
  auto records = gridRecordsFromGeometry(*geometry, *grid);
  EXPECT_TRUE(records);
  return *records;
}

void expectNoNaN(const CalibrationResult& r) {
  for (std::size_t i = 0; i < kCalibParamCount; ++i) {
    EXPECT_TRUE(std::isfinite(calibParamValue(r.params, static_cast<CalibParam>(i))));
    EXPECT_TRUE(std::isfinite(r.standardErrors[i]));
  }
  EXPECT_TRUE(std::isfinite(r.rmsResidualPx));
  for (const auto& res : r.residuals) EXPECT_TRUE(std::isfinite(res.dxPx) && std::isfinite(res.dyPx));
}

TEST(Calibration, SquareGridIsThePapersEightyOnePositions) {
  const auto grid = squareGrid(8.0, 2.0);
  ASSERT_TRUE(grid);
  ASSERT_EQ(grid->size(), 81u);
  EXPECT_DOUBLE_EQ(grid->front().outerDeg, -8.0);
  EXPECT_DOUBLE_EQ(grid->front().innerDeg, -8.0);
  EXPECT_DOUBLE_EQ((*grid)[1].outerDeg, -6.0);
  EXPECT_DOUBLE_EQ(grid->back().innerDeg, 8.0);
  EXPECT_FALSE(squareGrid(8.0, 0.0));
}

TEST(Calibration, NoiseFreeGridGivesEveryChosenParameterBack) {
  const BenchGeometryParams truth = chosenTruth();
  const auto records = paperGrid(truth);
  const auto r = calibrate(records);  // Full, started from the paper's nominal geometry
  ASSERT_TRUE(r) << r.error().message;
  ASSERT_TRUE(r->usable) << r->reason;
  EXPECT_EQ(r->fitted.size(), 9u);
  ASSERT_EQ(r->held.size(), 1u);
  EXPECT_EQ(r->held[0], CalibParam::K2);
  EXPECT_NEAR(r->value(CalibParam::FocalLength), truth.focalPx, 1e-7);
  EXPECT_NEAR(r->value(CalibParam::PrincipalX), truth.principalXPx, 1e-7);
  EXPECT_NEAR(r->value(CalibParam::PrincipalY), truth.principalYPx, 1e-7);
  EXPECT_NEAR(r->value(CalibParam::K1), truth.distortion.k1, 1e-10);
  EXPECT_NEAR(r->value(CalibParam::MountX), truth.mountXDeg, 1e-9);
  EXPECT_NEAR(r->value(CalibParam::MountY), truth.mountYDeg, 1e-9);
  EXPECT_NEAR(r->value(CalibParam::MountZ), truth.mountZDeg, 1e-9);
  EXPECT_NEAR(r->value(CalibParam::CollimatorAzimuth), truth.collimatorAzimuthDeg, 1e-9);
  EXPECT_NEAR(r->value(CalibParam::CollimatorElevation), truth.collimatorElevationDeg, 1e-9);
  EXPECT_LT(r->rmsResidualPx, 1e-9);
  EXPECT_EQ(r->positionsUsed, 81u);
  EXPECT_EQ(r->degreesOfFreedom, 162 - 9);
  EXPECT_GT(r->iterations, 0);

  const auto geometry = BenchGeometry::create(r->params);
  ASSERT_TRUE(geometry);
  const auto accuracy = singleStarAccuracy(records, *geometry);
  ASSERT_TRUE(accuracy) << accuracy.error().message;
  EXPECT_EQ(accuracy->positions, 81u);
  EXPECT_LT(accuracy->rms.totalArcsec, 0.01);
  EXPECT_LT(accuracy->rms.xArcsec, 0.01);
  EXPECT_LT(accuracy->rms.yArcsec, 0.01);
}

TEST(Calibration, MirroredBenchAndADistantStartConverge) {
  BenchGeometryParams truth = chosenTruth();
  truth.signX = -1;
  truth.signY = -1;
  CalibrationOptions o;
  o.nominal.signX = -1;  // signs come from the bench file, never fitted
  o.nominal.signY = -1;
  o.nominal.focalPx *= 1.02;  // 2 % off, 58 px
  o.nominal.principalXPx += 10.0;
  const auto r = calibrate(paperGrid(truth), o);
  ASSERT_TRUE(r && r->usable) << (r ? r->reason : r.error().message);
  EXPECT_NEAR(r->value(CalibParam::FocalLength), truth.focalPx, 1e-6);
  EXPECT_NEAR(r->value(CalibParam::MountZ), truth.mountZDeg, 1e-9);
  EXPECT_NEAR(r->value(CalibParam::K1), truth.distortion.k1, 1e-10);
  EXPECT_LT(r->rmsResidualPx, 1e-9);
}

TEST(Calibration, SecondOrderDistortionComesBackWhenAsked) {
  BenchGeometryParams truth = chosenTruth();
  truth.distortion = RadialDistortion{-0.03, 0.2};
  const auto records = paperGrid(truth);
  CalibrationOptions o;
  o.fitK2 = true;
  const auto r = calibrate(records, o);
  ASSERT_TRUE(r && r->usable) << (r ? r->reason : r.error().message);
  EXPECT_TRUE(r->held.empty());
  EXPECT_NEAR(r->value(CalibParam::K1), -0.03, 1e-9);
  EXPECT_NEAR(r->value(CalibParam::K2), 0.2, 1e-7);
  EXPECT_NEAR(r->value(CalibParam::FocalLength), truth.focalPx, 1e-6);
  EXPECT_LT(r->rmsResidualPx, 1e-9);
}

TEST(Calibration, CorrelationsAreAProperMatrixAndTheFullSetIsConditioned) {
  const auto records = paperGrid(chosenTruth());
  const auto r = calibrate(records);
  ASSERT_TRUE(r && r->usable);
  const auto n = static_cast<Eigen::Index>(r->fitted.size());
  ASSERT_EQ(r->correlation.rows(), n);
  double worst = 0.0;
  for (Eigen::Index a = 0; a < n; ++a) {
    EXPECT_NEAR(r->correlation(a, a), 1.0, 1e-12);
    for (Eigen::Index b = 0; b < n; ++b) {
      EXPECT_NEAR(r->correlation(a, b), r->correlation(b, a), 1e-12);
      EXPECT_LE(std::abs(r->correlation(a, b)), 1.0 + 1e-12);
      if (a != b) worst = std::max(worst, std::abs(r->correlation(a, b)));
    }
  }
  // The figures docs/analysis-model.md quotes for the paper's grid.
  EXPECT_LT(worst, 0.97);
  EXPECT_GT(r->conditionNumber, 100.0);
  EXPECT_LT(r->conditionNumber, 2000.0);
  EXPECT_FALSE(r->correlationOf(CalibParam::K1, CalibParam::K2));
  ASSERT_TRUE(r->correlationOf(CalibParam::FocalLength, CalibParam::K1));
  EXPECT_LT(*r->correlationOf(CalibParam::FocalLength, CalibParam::K1), -0.8);  // f and k1 trade scale
}

// Seeded noise: the stated standard errors must describe the scatter of the estimates.
TEST(Calibration, NoisyGridsScatterWithinTheirStatedUncertainties) {
  const BenchGeometryParams truth = chosenTruth();
  const auto clean = paperGrid(truth);
  int within = 0, total = 0;
  double worstZ = 0.0;
  double varianceRatio = 0.0;
  const int seeds = 30;
  const double noisePx = 0.02;
  for (int seed = 0; seed < seeds; ++seed) {
    Random rng(1000 + static_cast<std::uint64_t>(seed));
    auto records = clean;
    for (auto& rec : records) {
      rec.xPx += rng.normal(0.0, noisePx);
      rec.yPx += rng.normal(0.0, noisePx);
    }
    const auto r = calibrate(records);
    ASSERT_TRUE(r && r->usable) << seed;
    expectNoNaN(*r);
    varianceRatio += r->residualVariance / (noisePx * noisePx) / seeds;
    for (CalibParam p : r->fitted) {
      const double z = (r->value(p) - calibParamValue(truth, p)) / r->standardError(p);
      worstZ = std::max(worstZ, std::abs(z));
      within += std::abs(z) <= 1.0 ? 1 : 0;
      ++total;
    }
  }
  const double fraction = static_cast<double>(within) / total;
  RecordProperty("fraction_within_1se", std::to_string(fraction));
  std::printf("within 1 SE: %d of %d (%.3f), worst |z| %.2f, s^2/noise^2 %.3f\n", within, total, fraction,
              worstZ, varianceRatio);
  EXPECT_GT(fraction, 0.58) << within << " of " << total;
  EXPECT_LT(fraction, 0.78) << within << " of " << total;
  EXPECT_LT(worstZ, 4.5);
  EXPECT_NEAR(varianceRatio, 1.0, 0.1);  // s^2 estimates the noise variance
}

TEST(Calibration, WeightedFitUsesThePositionsStds) {
  const BenchGeometryParams truth = chosenTruth();
  auto records = paperGrid(truth);
  Random rng(7);
  for (std::size_t i = 0; i < records.size(); ++i) {
    // Half the positions ten times noisier; their stds say so.
    const double s = (i % 2 == 0) ? 0.01 : 0.1;
    records[i].stdXPx = s;
    records[i].stdYPx = s;
    records[i].count = 1;
    records[i].xPx += rng.normal(0.0, s);
    records[i].yPx += rng.normal(0.0, s);
  }
  CalibrationOptions weighted;
  weighted.weighted = true;
  const auto w = calibrate(records, weighted);
  const auto u = calibrate(records);
  ASSERT_TRUE(w && w->usable && u && u->usable);
  EXPECT_LT(w->standardError(CalibParam::FocalLength), u->standardError(CalibParam::FocalLength));
  EXPECT_NEAR(w->residualVariance, 1.0, 0.35);  // chi2 / dof with true weights
  EXPECT_LT(std::abs(w->value(CalibParam::FocalLength) - truth.focalPx),
            4.0 * w->standardError(CalibParam::FocalLength));
}

TEST(Calibration, FoldedParametrisationIsExactWithoutTiltsAndBiasedWithThem) {
  BenchGeometryParams truth = chosenTruth();
  truth.mountXDeg = truth.mountYDeg = 0.0;
  truth.collimatorAzimuthDeg = truth.collimatorElevationDeg = 0.0;
  CalibrationOptions o;
  o.parametrisation = Parametrisation::PrincipalPointAndRoll;
  const auto exact = calibrate(paperGrid(truth), o);
  ASSERT_TRUE(exact && exact->usable);
  EXPECT_EQ(exact->held.size(), 5u);  // k2, two tilts, the collimator's two angles
  EXPECT_NEAR(exact->value(CalibParam::FocalLength), truth.focalPx, 1e-7);
  EXPECT_NEAR(exact->value(CalibParam::MountZ), truth.mountZDeg, 1e-9);
  EXPECT_LT(exact->conditionNumber, 20.0);

  // With tilts the principal point carries them and a second-order residual stays.
  const auto folded = calibrate(paperGrid(chosenTruth()), o);
  ASSERT_TRUE(folded && folded->usable);
  EXPECT_GT(folded->rmsResidualPx, 0.005);
  EXPECT_NEAR(folded->value(CalibParam::MountZ), 0.3, 1e-3);
}

TEST(Calibration, DegenerateGridIsNotUsableAndNamesTheCombination) {
  // One scan line: nothing separates the tilts, the collimator and the principal point.
  const auto geometry = BenchGeometry::create(chosenTruth());
  ASSERT_TRUE(geometry);
  std::vector<TurntableAngles> line;
  for (int i = -4; i <= 4; ++i) line.push_back(TurntableAngles{2.0 * i, 0.0});
  const auto records = gridRecordsFromGeometry(*geometry, line);
  ASSERT_TRUE(records);
  const auto r = calibrate(*records);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r->usable);
  EXPECT_NE(r->reason.find("degenerate"), std::string::npos) << r->reason;
  EXPECT_NE(r->reason.find("_deg"), std::string::npos) << r->reason;
  expectNoNaN(*r);

  // A tiny grid: the second-order terms vanish, the Full set is refused as well.
  const auto tiny = squareGrid(0.2, 0.05);
  const auto tinyRecords = gridRecordsFromGeometry(*geometry, *tiny);
  const auto t = calibrate(*tinyRecords);
  ASSERT_TRUE(t);
  EXPECT_FALSE(t->usable);
  EXPECT_NE(t->reason.find("degenerate"), std::string::npos) << t->reason;
  expectNoNaN(*t);
}

TEST(Calibration, MissingPositionsAreNotUsableUnlessAllowed) {
  const BenchGeometryParams truth = chosenTruth();
  auto records = paperGrid(truth);
  records[10].count = 0;
  records[10].xPx = std::nan("");
  records[40].count = 0;
  const auto r = calibrate(records);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_FALSE(r->usable);
  EXPECT_NE(r->reason.find("2 missing"), std::string::npos) << r->reason;
  EXPECT_EQ(r->positionsMissing, 2u);
  expectNoNaN(*r);

  CalibrationOptions o;
  o.allowMissingPositions = true;
  const auto a = calibrate(records, o);
  ASSERT_TRUE(a && a->usable) << (a ? a->reason : a.error().message);
  EXPECT_EQ(a->positionsUsed, 79u);
  EXPECT_FALSE(a->residuals[10].present);
  EXPECT_NEAR(a->value(CalibParam::FocalLength), truth.focalPx, 1e-6);

  const auto geometry = BenchGeometry::create(a->params);
  const auto accuracy = singleStarAccuracy(records, *geometry);
  ASSERT_TRUE(accuracy);
  EXPECT_EQ(accuracy->positions, 79u);
  EXPECT_FALSE(accuracy->present[40]);
}

TEST(Calibration, TooFewPositionsAreNotUsable) {
  const auto records = paperGrid(chosenTruth());
  const std::vector<GridRecord> four(records.begin(), records.begin() + 4);
  const auto r = calibrate(four);
  ASSERT_TRUE(r);
  EXPECT_FALSE(r->usable);
  EXPECT_NE(r->reason.find("4 positions"), std::string::npos) << r->reason;
  expectNoNaN(*r);
  const auto none = calibrate(std::span<const GridRecord>{});
  ASSERT_TRUE(none);
  EXPECT_FALSE(none->usable);
}

TEST(Calibration, MalformedInputIsRefusedNamingTheRecord) {
  auto records = paperGrid(chosenTruth());
  auto bad = records;
  bad[3].innerDeg = std::numeric_limits<double>::infinity();
  auto r = calibrate(bad);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("record 3"), std::string::npos);
  bad = records;
  bad[5].stdXPx = -1.0;
  EXPECT_FALSE(calibrate(bad));
  CalibrationOptions weighted;
  weighted.weighted = true;
  EXPECT_FALSE(calibrate(records, weighted));  // stds are 0
  CalibrationOptions none;
  none.parametrisation = Parametrisation::Custom;
  EXPECT_FALSE(calibrate(records, none));  // nothing free
  CalibrationOptions badNominal;
  badNominal.nominal.focalPx = -1.0;
  EXPECT_FALSE(calibrate(records, badNominal));
}

TEST(SingleStarAccuracy, AKnownCentroidOffsetGivesItsAngle) {
  const auto geometry = BenchGeometry::create(chosenTruth());
  ASSERT_TRUE(geometry);
  auto records = paperGrid(chosenTruth());
  const std::size_t k = 60;
  const double dx = 0.1;
  records[k].xPx += dx;
  const auto a = singleStarAccuracy(records, *geometry);
  ASSERT_TRUE(a);
  // The expected components from the geometry's own normalised coordinates.
  const auto& p = geometry->params();
  const auto before = p.distortion.undistort((records[k].xPx - dx - p.principalXPx) / p.focalPx,
                                             (records[k].yPx - p.principalYPx) / p.focalPx);
  const auto after = p.distortion.undistort((records[k].xPx - p.principalXPx) / p.focalPx,
                                            (records[k].yPx - p.principalYPx) / p.focalPx);
  ASSERT_TRUE(before && after);
  const double arcsec = 180.0 / std::numbers::pi * 3600.0;
  const double ex = (std::atan((*after)[0]) - std::atan((*before)[0])) * arcsec;
  EXPECT_NEAR(a->perPosition[k].xArcsec, ex, 1e-6);
  EXPECT_NEAR(a->perPosition[k].xArcsec, 0.1 * 71.0, 0.3);  // about 71" per pixel
  EXPECT_NEAR(a->perPosition[k].yArcsec, (std::atan((*after)[1]) - std::atan((*before)[1])) * arcsec, 1e-6);
  // Off axis the two component angles are not orthogonal: the total is the true separation.
  EXPECT_NEAR(
      a->perPosition[k].totalArcsec / std::hypot(a->perPosition[k].xArcsec, a->perPosition[k].yArcsec), 1.0,
      5e-3);
  EXPECT_NEAR(a->rms.xArcsec, std::abs(a->perPosition[k].xArcsec) / 9.0, 1e-6);  // one of 81
  EXPECT_LT(a->perPosition[0].totalArcsec, 1e-6);
}

TEST(SingleStarAccuracy, RefusesAGridWithoutCentroids) {
  auto records = paperGrid(chosenTruth());
  for (auto& r : records) r.count = 0;
  const auto geometry = BenchGeometry::create(chosenTruth());
  EXPECT_FALSE(singleStarAccuracy(records, *geometry));
}

TEST(SingleStarAccuracy, CompensatedCentroidInvertsTheModels) {
  const SineModel sx{0.05, -2.56, 0.01};
  const SineModel sy{0.04, 0.7, -0.02};
  const auto mx = HarmonicModel::fromSine(sx), my = HarmonicModel::fromSine(sy);
  const ImagePoint truth{512.3, 498.77};
  const ImagePoint measured{truth.xPx + sx.valueAt(truth.xPx), truth.yPx + sy.valueAt(truth.yPx)};
  const auto c = compensateCentroid(mx, my, measured);
  ASSERT_TRUE(c);
  EXPECT_NEAR(c->xPx, truth.xPx, 1e-11);
  EXPECT_NEAR(c->yPx, truth.yPx, 1e-11);
  const auto steep = HarmonicModel::fromSine(SineModel{0.2, 0.0, 0.0});  // slope 1.26: refused
  EXPECT_FALSE(compensateCentroid(steep, my, measured));
}

// The paper's flow on a known answer: S-curve errors on both axes spoil the calibration; the same
// models compensate them and the recalibration is exact again.
TEST(SingleStarAccuracy, BeforeAndAfterCompensation) {
  const BenchGeometryParams truth = chosenTruth();
  auto records = paperGrid(truth);
  const SineModel sx{0.05, -2.56, 0.0};
  const SineModel sy{0.045, 1.1, 0.0};
  for (auto& r : records) {
    r.xPx += sx.valueAt(r.xPx);
    r.yPx += sy.valueAt(r.yPx);
  }
  const auto result = calibrateBeforeAfter(
      records, CalibrationOptions{}, ScurveModels{HarmonicModel::fromSine(sx), HarmonicModel::fromSine(sy)});
  ASSERT_TRUE(result) << result.error().message;
  ASSERT_TRUE(result->before.accuracy);
  ASSERT_TRUE(result->after && result->after->accuracy);
  const auto& b = result->before.accuracy->rms;
  const auto& a = result->after->accuracy->rms;
  // A 0.05 px sine is 0.035 px rms, about 2.5"; the fit absorbs a little of it.
  EXPECT_GT(b.xArcsec, 1.5);
  EXPECT_LT(b.xArcsec, 3.0);
  EXPECT_GT(b.yArcsec, 1.3);
  EXPECT_NEAR(b.totalArcsec, std::hypot(b.xArcsec, b.yArcsec), 0.01);
  EXPECT_LT(a.totalArcsec, 0.01);
  ASSERT_TRUE(result->improvementPct);
  EXPECT_GT(result->improvementPct->totalArcsec, 99.0);
  EXPECT_NEAR(result->after->calibration.value(CalibParam::FocalLength), truth.focalPx, 1e-6);

  const auto noModels = calibrateBeforeAfter(records, CalibrationOptions{});
  ASSERT_TRUE(noModels);
  EXPECT_FALSE(noModels->after);
  EXPECT_FALSE(noModels->improvementPct);
}

}  // namespace
}  // namespace sb::analysis
