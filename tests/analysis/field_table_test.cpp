#include "analysis/field_table.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "analysis/random.h"

namespace sb::analysis {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

const BenchGeometry& geometry() {
  static const BenchGeometry g = *BenchGeometry::create(BenchGeometryParams::paperDefaults());
  return g;
}

// The paper's scan: 150 steps of 0.0004 deg from `startDeg` on the scanned axis, the other fixed.
ScanRecord scan(std::string name, ScanAxis axis, double startDeg, double otherDeg, double amplitudePx,
                double phaseRad, double noisePx, std::uint64_t seed, int steps = 150) {
  ScanRecord s{std::move(name), "scurve_field", axis, {}};
  Random rng(seed);
  for (int i = 0; i < steps; ++i) {
    const double cmd = startDeg + 0.0004 * i;
    const double outer = axis == ScanAxis::Outer ? cmd : otherDeg;
    const double inner = axis == ScanAxis::Outer ? otherDeg : cmd;
    const auto p = geometry().imagePoint(outer, inner);
    const double truePx = axis == ScanAxis::Outer ? p->xPx : p->yPx;
    const double measured =
        truePx + amplitudePx * std::sin(kTwoPi * truePx + phaseRad) + rng.normal(0.0, noisePx);
    s.positions.push_back(ScanPosition{cmd, otherDeg, measured, 0.01, 20});
  }
  return s;
}

TEST(FieldTable, CentreRowFirstAndTheCentreModelServesASameSineField) {
  const std::vector<ScanRecord> scans{scan("field-x-2", ScanAxis::Outer, 2.0, 0.0, 0.062, -2.56, 0.005, 2),
                                      scan("center-x", ScanAxis::Outer, 0.0, 0.0, 0.062, -2.56, 0.005, 1),
                                      scan("field-x-8", ScanAxis::Outer, 8.0, 0.0, 0.062, -2.56, 0.005, 3)};
  const auto t = fieldTable(scans, geometry());
  ASSERT_TRUE(t) << t.error().message;
  EXPECT_TRUE(t->notComputed.empty());
  ASSERT_EQ(t->rows.size(), 3u);
  EXPECT_EQ(t->rows[0].name, "center-x");
  EXPECT_TRUE(t->rows[0].centre);
  EXPECT_EQ(t->rows[1].name, "field-x-2");
  EXPECT_FALSE(t->rows[1].centre);
  EXPECT_EQ(t->rows[2].procedure, "scurve_field");
  EXPECT_DOUBLE_EQ(t->rows[2].outerDeg, 8.0);
  EXPECT_NEAR(t->rows[2].fieldAngleDeg, 8.03, 0.01);
  EXPECT_NEAR(t->rows[0].fieldAngleDeg, 0.03, 0.01);
  for (const auto& r : t->rows) {
    // A 0.062 px sine has a std of 0.044 px; its own model leaves the noise, which the inverse
    // x = xm - delta(x) passes on divided by 1 + delta'(x) (up to 1 / (1 - 2 pi A) = 1.6).
    EXPECT_NEAR(r.stdBeforePx, 0.062 / std::sqrt(2.0), 0.003) << r.name;
    EXPECT_GT(r.stdAfterOwnModelPx, 0.0045) << r.name;
    EXPECT_LT(r.stdAfterOwnModelPx, 0.007) << r.name;
    ASSERT_TRUE(r.stdAfterCentreModelPx && r.improvementCentreModelPct) << r.name;
    EXPECT_LT(*r.stdAfterCentreModelPx, 0.008) << r.name;
    EXPECT_GT(*r.improvementCentreModelPct, 80.0) << r.name;
  }
  EXPECT_DOUBLE_EQ(*t->rows[0].stdAfterCentreModelPx, t->rows[0].stdAfterOwnModelPx);
}

TEST(FieldTable, AShiftedPhaseOffAxisIsServedWorseByTheCentreModel) {
  const std::vector<ScanRecord> scans{
      scan("center-x", ScanAxis::Outer, 0.0, 0.0, 0.062, -2.56, 0.005, 1),
      scan("field-x-6", ScanAxis::Outer, 6.0, 0.0, 0.062, -2.56 + 1.0, 0.005, 4)};
  const auto t = fieldTable(scans, geometry());
  ASSERT_TRUE(t && t->rows.size() == 2u);
  const auto& r = t->rows[1];
  // Residual of a sine compensated with one shifted by 1 rad: 2 A sin(0.5) / sqrt 2.
  EXPECT_NEAR(*r.stdAfterCentreModelPx, std::hypot(2.0 * 0.062 * std::sin(0.5) / std::sqrt(2.0), 0.005),
              0.004);
  EXPECT_LT(r.stdAfterOwnModelPx, 0.007);
}

TEST(FieldTable, BothAxesEachWithItsCentre) {
  const std::vector<ScanRecord> scans{scan("center-y", ScanAxis::Inner, 0.0, 0.0, 0.05, 0.7, 0.003, 5),
                                      scan("center-x", ScanAxis::Outer, 0.0, 0.0, 0.062, -2.56, 0.003, 1),
                                      scan("field-y-4", ScanAxis::Inner, 4.0, 0.0, 0.05, 0.7, 0.003, 6)};
  const auto t = fieldTable(scans, geometry(), FieldTableOptions{3, std::nullopt, std::nullopt});
  ASSERT_TRUE(t && t->rows.size() == 3u);
  EXPECT_EQ(t->rows[0].name, "center-x");
  EXPECT_EQ(t->rows[1].name, "center-y");
  EXPECT_TRUE(t->rows[1].centre);
  EXPECT_EQ(t->rows[2].axis, ScanAxis::Inner);
  EXPECT_DOUBLE_EQ(t->rows[2].innerDeg, 4.0);
  EXPECT_GT(*t->rows[2].improvementCentreModelPct, 80.0);
}

TEST(FieldTable, WithoutACentreTheCentreColumnsAreListedAsNotComputed) {
  const std::vector<ScanRecord> scans{scan("field-x-2", ScanAxis::Outer, 2.0, 0.0, 0.062, -2.56, 0.005, 2)};
  const auto t = fieldTable(scans, geometry());
  ASSERT_TRUE(t && t->rows.size() == 1u);
  EXPECT_FALSE(t->rows[0].stdAfterCentreModelPx);
  ASSERT_EQ(t->notComputed.size(), 1u);
  EXPECT_NE(t->notComputed[0].why.find("outer = inner = 0"), std::string::npos);

  // A given model (e.g. --model) fills them, and no row claims to be the centre.
  FieldTableOptions o;
  o.centreModelX = HarmonicModel::fromSine(SineModel{0.062, -2.56, 0.0});
  const auto g = fieldTable(scans, geometry(), o);
  ASSERT_TRUE(g && g->rows.size() == 1u);
  EXPECT_TRUE(g->notComputed.empty());
  EXPECT_FALSE(g->rows[0].centre);
  EXPECT_GT(*g->rows[0].improvementCentreModelPct, 80.0);
}

TEST(FieldTable, AScanShorterThanAPixelIsNotComputedAndTheRestStands) {
  const std::vector<ScanRecord> scans{scan("center-x", ScanAxis::Outer, 0.0, 0.0, 0.062, -2.56, 0.005, 1),
                                      scan("short", ScanAxis::Outer, 4.0, 0.0, 0.062, -2.56, 0.005, 7, 20)};
  const auto t = fieldTable(scans, geometry());
  ASSERT_TRUE(t);
  ASSERT_EQ(t->rows.size(), 1u);
  ASSERT_EQ(t->notComputed.size(), 1u);
  EXPECT_NE(t->notComputed[0].what.find("short"), std::string::npos);
}

TEST(FieldTable, RefusesBadOptions) {
  const std::vector<ScanRecord> scans{scan("center-x", ScanAxis::Outer, 0.0, 0.0, 0.062, -2.56, 0.005, 1)};
  EXPECT_FALSE(fieldTable(scans, geometry(), FieldTableOptions{-1, std::nullopt, std::nullopt}));
  FieldTableOptions steep;
  steep.centreModelX = HarmonicModel::fromSine(SineModel{0.3, 0.0, 0.0});
  EXPECT_FALSE(fieldTable(scans, geometry(), steep));
  const auto empty = fieldTable(std::span<const ScanRecord>{}, geometry());
  ASSERT_TRUE(empty);
  EXPECT_TRUE(empty->rows.empty());
}

}  // namespace
}  // namespace sb::analysis
