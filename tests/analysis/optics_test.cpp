#include "analysis/optics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

namespace sb::analysis {
namespace {

constexpr double kPi = std::numbers::pi;
double rad(double deg) {
  return deg * kPi / 180.0;
}
double sec2(double deg) {
  return 1.0 / (std::cos(rad(deg)) * std::cos(rad(deg)));
}

BenchGeometry paperGeometry() {
  return *BenchGeometry::create(BenchGeometryParams::paperDefaults());
}

TEST(Optics, FocalLengthOfThePaperSensor) {
  // 512 px * 15 um / tan(10 deg) = 43.56 mm = 2903.7 px.
  const double expectedMm = 512 * 0.015 / std::tan(rad(10.0));
  ASSERT_TRUE(focalLengthMm(20.0, 1024, 15.0));
  EXPECT_NEAR(*focalLengthMm(20.0, 1024, 15.0), expectedMm, 1e-12);
  EXPECT_NEAR(*focalLengthMm(20.0, 1024, 15.0), 43.56, 0.005);
  EXPECT_NEAR(*focalLengthPx(20.0, 1024), 2903.7, 0.05);
}

TEST(Optics, FocalLengthRefusesBadInput) {
  EXPECT_FALSE(focalLengthPx(0.0, 1024));
  EXPECT_FALSE(focalLengthPx(180.0, 1024));
  EXPECT_FALSE(focalLengthPx(std::nan(""), 1024));
  EXPECT_FALSE(focalLengthPx(20.0, 0));
  const auto r = focalLengthMm(20.0, 1024, -1.0);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("pitch"), std::string::npos);
}

TEST(Optics, StepOfFourTenThousandthsOfADegreeAtTheCentre) {
  const double f = *focalLengthPx(20.0, 1024);
  EXPECT_NEAR(stepPx(0.0, 0.0004, f), 0.0203, 0.0001);
  EXPECT_NEAR(stepPx(0.0, 0.0004, f), f * std::tan(rad(0.0004)), 1e-12);
  EXPECT_NEAR(plateScalePxPerDeg(0.0, f), f * kPi / 180.0, 1e-9);
}

TEST(Optics, StepAtEightDegreesIsLargerBySecSquared) {
  const double f = *focalLengthPx(20.0, 1024);
  const double centre = stepPx(0.0, 0.0004, f);
  const double off = stepPx(8.0, 0.0004, f);
  EXPECT_NEAR(off / centre, sec2(8.0), 1e-4);
  EXPECT_GT(off / centre, 1.019);  // 2 % more: 0.06 px over a 3-px scan
  EXPECT_NEAR(plateScalePxPerDeg(8.0, f) / plateScalePxPerDeg(0.0, f), sec2(8.0), 1e-12);
}

TEST(Optics, DegreesAndPixelsRoundTripAtAnyFieldAngle) {
  const double f = *focalLengthPx(20.0, 1024);
  for (double theta : {-9.0, -4.0, 0.0, 2.5, 8.0}) {
    for (double step : {0.0004, -0.01, 0.5}) {
      EXPECT_NEAR(stepDeg(theta, stepPx(theta, step, f), f), step, 1e-11) << theta << " " << step;
    }
    EXPECT_NEAR(fieldAngleDegAtRadius(radiusPxAtFieldAngle(theta, f), f), theta, 1e-12);
  }
}

TEST(Optics, ZeroAnglesImageAtThePrincipalPoint) {
  const auto p = paperGeometry().imagePoint(0.0, 0.0);
  ASSERT_TRUE(p);
  EXPECT_DOUBLE_EQ(p->xPx, 511.5);
  EXPECT_DOUBLE_EQ(p->yPx, 511.5);
}

TEST(Optics, OuterMovesTowardsPlusXAndInnerTowardsPlusY) {
  const BenchGeometry g = paperGeometry();
  const auto outer = *g.imagePoint(0.0004, 0.0);
  EXPECT_NEAR(outer.xPx - 511.5, 0.0203, 0.0001);
  EXPECT_DOUBLE_EQ(outer.yPx, 511.5);
  const auto inner = *g.imagePoint(0.0, 0.0004);
  EXPECT_NEAR(inner.yPx - 511.5, 0.0203, 0.0001);
  EXPECT_DOUBLE_EQ(inner.xPx, 511.5);
}

TEST(Optics, ImagePointMatchesTheClosedFormWithoutMountingError) {
  // u = Rx(i)^T Ry(o)^T z = (-sin o, cos o sin i, cos o cos i), so
  // x = cx + f tan(o) / cos(i) and y = cy + f tan(i): outer moves x only, inner moves y and x
  // only to second order.
  const BenchGeometry g = paperGeometry();
  const double f = g.focalPx();
  for (double o : {-8.0, -1.0, 0.0, 3.0, 8.0}) {
    for (double i : {-7.0, 0.0, 0.5, 6.0}) {
      const auto p = *g.imagePoint(o, i);
      EXPECT_NEAR(p.xPx, 511.5 + f * std::tan(rad(o)) / std::cos(rad(i)), 1e-9) << o << " " << i;
      EXPECT_NEAR(p.yPx, 511.5 + f * std::tan(rad(i)), 1e-9) << o << " " << i;
    }
  }
}

TEST(Optics, TurntableStepAtEightDegreesFollowsTheLocalPlateScale) {
  const BenchGeometry g = paperGeometry();
  const double centre = g.imagePoint(0.0004, 0.0)->xPx - g.imagePoint(0.0, 0.0)->xPx;
  const double edge = g.imagePoint(8.0004, 0.0)->xPx - g.imagePoint(8.0, 0.0)->xPx;
  EXPECT_NEAR(edge / centre, sec2(8.0), 1e-4);
}

TEST(Optics, AxisSignsFlipTheImageAxes) {
  BenchGeometryParams p = BenchGeometryParams::paperDefaults();
  p.signX = -1;
  p.signY = -1;
  const auto g = *BenchGeometry::create(p);
  const auto q = *g.imagePoint(1.0, 1.0);
  EXPECT_LT(q.xPx, 511.5);
  EXPECT_LT(q.yPx, 511.5);
  EXPECT_NEAR(q.yPx, 511.5 - p.focalPx * std::tan(rad(1.0)), 1e-9);
}

TEST(Optics, GeometryFromTheSensorOpticsTakesEveryGeometricField) {
  SensorOptics o;
  o.fieldOfViewDeg = 12.0;
  o.detectorPx = 2048;
  o.principalXPx = 1023.25;
  o.principalYPx = 1020.75;
  o.mountXDeg = 0.1;
  o.mountYDeg = -0.2;
  o.mountZDeg = 0.3;
  o.distortion = {0.01, -0.002};
  o.collimatorAzimuthDeg = 0.5;
  o.collimatorElevationDeg = -0.25;
  const auto g = BenchGeometryParams::fromOptics(o, {-1, +1});
  ASSERT_TRUE(g) << g.error().message;
  BenchGeometryParams expected;
  expected.focalPx = *focalLengthPx(12.0, 2048);
  expected.principalXPx = 1023.25;
  expected.principalYPx = 1020.75;
  expected.signX = -1;
  expected.signY = +1;
  expected.mountXDeg = 0.1;
  expected.mountYDeg = -0.2;
  expected.mountZDeg = 0.3;
  expected.collimatorAzimuthDeg = 0.5;
  expected.collimatorElevationDeg = -0.25;
  expected.distortion = {0.01, -0.002};
  expected.widthPx = expected.heightPx = 2048;
  EXPECT_EQ(*g, expected);
  EXPECT_TRUE(BenchGeometry::create(*g));
}

TEST(Optics, TheIdealSensorOpticsAreThePapersGeometry) {
  EXPECT_EQ(*BenchGeometryParams::fromOptics(SensorOptics{}, ImageAxisSigns{}),
            BenchGeometryParams::paperDefaults());
}

TEST(Optics, GeometryFromOpticsWithNoFocalLengthFails) {
  SensorOptics o;
  o.fieldOfViewDeg = 0.0;
  EXPECT_FALSE(BenchGeometryParams::fromOptics(o, {}));
}

TEST(Optics, CollimatorAlignmentShiftsTheZeroPoint) {
  BenchGeometryParams p = BenchGeometryParams::paperDefaults();
  p.collimatorAzimuthDeg = 0.1;
  p.collimatorElevationDeg = -0.05;
  const auto g = *BenchGeometry::create(p);
  const auto atAlignment = *g.imagePoint(0.1, -0.05);
  EXPECT_NEAR(atAlignment.xPx, 511.5, 1e-9);
  EXPECT_NEAR(atAlignment.yPx, 511.5, 1e-9);
  const auto atZero = *g.imagePoint(0.0, 0.0);
  EXPECT_NEAR(atZero.xPx, 511.5 - p.focalPx * std::tan(rad(0.1)), 0.01);
  EXPECT_NEAR(atZero.yPx, 511.5 + p.focalPx * std::tan(rad(0.05)), 0.01);
}

TEST(Optics, MountingRotationAboutTheBoresightTurnsTheImage) {
  BenchGeometryParams p = BenchGeometryParams::paperDefaults();
  p.mountZDeg = 1.0;
  const auto g = *BenchGeometry::create(p);
  const auto q = *g.imagePoint(2.0, 0.0);
  // A rotation about z turns (ux, uy) by 1 deg; with the mirrored x readout the image turns by -1 deg.
  const double r = p.focalPx * std::tan(rad(2.0));
  EXPECT_NEAR(q.xPx - 511.5, r * std::cos(rad(1.0)), 1e-9);
  EXPECT_NEAR(q.yPx - 511.5, -r * std::sin(rad(1.0)), 1e-9);
}

TEST(Optics, RadialDistortionForwardAndInverse) {
  const RadialDistortion d{0.05, -0.02};
  const auto fwd = d.distort(0.1, -0.05);
  const double r2 = 0.1 * 0.1 + 0.05 * 0.05;
  EXPECT_NEAR(fwd[0], 0.1 * (1 + 0.05 * r2 - 0.02 * r2 * r2), 1e-15);
  const auto back = d.undistort(fwd[0], fwd[1]);
  ASSERT_TRUE(back);
  EXPECT_NEAR((*back)[0], 0.1, 1e-14);
  EXPECT_NEAR((*back)[1], -0.05, 1e-14);
}

TEST(Optics, DistortionActsAboutThePrincipalPoint) {
  BenchGeometryParams p = BenchGeometryParams::paperDefaults();
  p.principalXPx = 520.0;
  p.distortion = {0.1, 0.0};
  const auto g = *BenchGeometry::create(p);
  EXPECT_NEAR(g.imagePoint(0.0, 0.0)->xPx, 520.0, 1e-12);
  const double t = std::tan(rad(8.0));
  EXPECT_NEAR(g.imagePoint(8.0, 0.0)->xPx, 520.0 + p.focalPx * t * (1 + 0.1 * t * t), 1e-9);
}

TEST(Optics, FieldAngleOfADetectorPoint) {
  const BenchGeometry g = paperGeometry();
  for (double o : {0.0, 3.0, 8.0}) {
    for (double i : {0.0, -5.0}) {
      const auto q = *g.imagePoint(o, i);
      const double expected = std::acos(std::cos(rad(o)) * std::cos(rad(i))) * 180.0 / kPi;
      EXPECT_NEAR(*g.fieldAngleDeg(q.xPx, q.yPx), expected, 1e-9);
    }
  }
}

TEST(Optics, ImagePointAndAnglesRoundTripWithEveryErrorSource) {
  BenchGeometryParams p = BenchGeometryParams::paperDefaults();
  p.principalXPx = 509.3;
  p.principalYPx = 514.1;
  p.mountXDeg = 0.1;
  p.mountYDeg = -0.2;
  p.mountZDeg = 0.3;
  p.collimatorAzimuthDeg = 0.05;
  p.collimatorElevationDeg = -0.03;
  p.distortion = {0.05, -0.01};
  const auto g = BenchGeometry::create(p);
  ASSERT_TRUE(g) << g.error().message;
  for (double o = -8.0; o <= 8.0; o += 2.0) {
    for (double i = -8.0; i <= 8.0; i += 4.0) {
      const auto q = g->imagePoint(o, i);
      ASSERT_TRUE(q);
      const auto a = g->anglesForImagePoint(q->xPx, q->yPx);
      ASSERT_TRUE(a) << a.error().message;
      EXPECT_NEAR(a->outerDeg, o, 1e-9);
      EXPECT_NEAR(a->innerDeg, i, 1e-9);
    }
  }
}

TEST(Optics, CreateRefusesBadParameters) {
  auto bad = [](auto change) {
    BenchGeometryParams p = BenchGeometryParams::paperDefaults();
    change(p);
    return BenchGeometry::create(p);
  };
  EXPECT_FALSE(bad([](BenchGeometryParams& p) { p.focalPx = 0.0; }));
  EXPECT_FALSE(bad([](BenchGeometryParams& p) { p.signX = 2; }));
  EXPECT_FALSE(bad([](BenchGeometryParams& p) { p.principalYPx = std::nan(""); }));
  EXPECT_FALSE(bad([](BenchGeometryParams& p) { p.distortion.k1 = std::nan(""); }));
  EXPECT_FALSE(bad([](BenchGeometryParams& p) { p.distortion.k2 = 2.0; }));
  const auto r = bad([](BenchGeometryParams& p) { p.mountYDeg = 10.0; });
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("mountYDeg"), std::string::npos);
}

TEST(Optics, ImagePointRefusesImpossibleAngles) {
  const BenchGeometry g = paperGeometry();
  EXPECT_FALSE(g.imagePoint(std::nan(""), 0.0));
  EXPECT_FALSE(g.imagePoint(70.0, 0.0));
  EXPECT_FALSE(g.imagePoint(180.0, 0.0));
  EXPECT_FALSE(g.anglesForImagePoint(std::nan(""), 1.0));
}

}  // namespace
}  // namespace sb::analysis
