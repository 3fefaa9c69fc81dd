#include "analysis/optics.h"

#include <cmath>
#include <numbers>
#include <string>

namespace sb::analysis {

namespace {

constexpr double kDegToRad = std::numbers::pi / 180.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;
// Beyond this the pinhole model of a 20-deg star sensor is meaningless; it also keeps uz > 0.
constexpr double kMaxFieldAngleDeg = 60.0;
constexpr double kMaxSmallAngleDeg = 5.0;

using Mat3 = std::array<double, 9>;
using Vec3 = std::array<double, 3>;

Mat3 rotX(double rad) {
  const double c = std::cos(rad), s = std::sin(rad);
  return {1, 0, 0, 0, c, -s, 0, s, c};
}
Mat3 rotY(double rad) {
  const double c = std::cos(rad), s = std::sin(rad);
  return {c, 0, s, 0, 1, 0, -s, 0, c};
}
Mat3 rotZ(double rad) {
  const double c = std::cos(rad), s = std::sin(rad);
  return {c, -s, 0, s, c, 0, 0, 0, 1};
}
Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 r{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) r[i * 3 + j] += a[i * 3 + k] * b[k * 3 + j];
  return r;
}
Vec3 rotate(const Mat3& m, const Vec3& v) {
  return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
          m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
Vec3 rotateBack(const Mat3& m, const Vec3& v) {
  return {m[0] * v[0] + m[3] * v[1] + m[6] * v[2], m[1] * v[0] + m[4] * v[1] + m[7] * v[2],
          m[2] * v[0] + m[5] * v[1] + m[8] * v[2]};
}
double wrapPi(double rad) {
  double r = std::remainder(rad, 2.0 * std::numbers::pi);
  if (r <= -std::numbers::pi) r += 2.0 * std::numbers::pi;
  return r;
}
bool finite(double v) {
  return std::isfinite(v);
}

}  // namespace

Result<double> focalLengthPx(double fieldOfViewDeg, int pixelCount) {
  if (!finite(fieldOfViewDeg) || fieldOfViewDeg <= 0.0 || fieldOfViewDeg >= 180.0)
    return fail(Errc::InvalidArgument, "focalLengthPx: field of view " + std::to_string(fieldOfViewDeg) +
                                           " deg is outside (0, 180)");
  if (pixelCount <= 0)
    return fail(Errc::InvalidArgument,
                "focalLengthPx: pixel count " + std::to_string(pixelCount) + " must be positive");
  return 0.5 * pixelCount / std::tan(0.5 * fieldOfViewDeg * kDegToRad);
}

Result<double> focalLengthMm(double fieldOfViewDeg, int pixelCount, double pixelPitchUm) {
  if (!finite(pixelPitchUm) || pixelPitchUm <= 0.0)
    return fail(Errc::InvalidArgument,
                "focalLengthMm: pixel pitch " + std::to_string(pixelPitchUm) + " um must be positive");
  return focalLengthPx(fieldOfViewDeg, pixelCount).map([&](double fPx) { return fPx * pixelPitchUm * 1e-3; });
}

double radiusPxAtFieldAngle(double fieldAngleDeg, double focalPx) {
  return focalPx * std::tan(fieldAngleDeg * kDegToRad);
}

double fieldAngleDegAtRadius(double radiusPx, double focalPx) {
  return std::atan(radiusPx / focalPx) * kRadToDeg;
}

double plateScalePxPerDeg(double fieldAngleDeg, double focalPx) {
  const double c = std::cos(fieldAngleDeg * kDegToRad);
  return focalPx / (c * c) * kDegToRad;
}

double stepPx(double fieldAngleDeg, double angleStepDeg, double focalPx) {
  return radiusPxAtFieldAngle(fieldAngleDeg + angleStepDeg, focalPx) -
         radiusPxAtFieldAngle(fieldAngleDeg, focalPx);
}

double stepDeg(double fieldAngleDeg, double imageStepPx, double focalPx) {
  return fieldAngleDegAtRadius(radiusPxAtFieldAngle(fieldAngleDeg, focalPx) + imageStepPx, focalPx) -
         fieldAngleDeg;
}

std::array<double, 2> RadialDistortion::distort(double xn, double yn) const {
  const double r2 = xn * xn + yn * yn;
  const double g = 1.0 + k1 * r2 + k2 * r2 * r2;
  return {xn * g, yn * g};
}

Result<std::array<double, 2>> RadialDistortion::undistort(double xd, double yd) const {
  const double rd = std::hypot(xd, yd);
  if (rd == 0.0 || (k1 == 0.0 && k2 == 0.0)) return std::array<double, 2>{xd, yd};
  // Solve r (1 + k1 r^2 + k2 r^4) = rd for r by Newton from r = rd; the distortion is a small
  // correction, so a handful of steps reach machine precision.
  double r = rd;
  for (int it = 0; it < 50; ++it) {
    const double r2 = r * r;
    const double g = r * (1.0 + k1 * r2 + k2 * r2 * r2) - rd;
    const double dg = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2;
    if (!(dg > 0.0))
      return fail(Errc::NotUsable,
                  "RadialDistortion::undistort: distortion is not monotonic at radius " + std::to_string(r));
    const double step = g / dg;
    r -= step;
    if (std::abs(step) <= 1e-15 * std::max(1.0, r)) {
      const double scale = r / rd;
      return std::array<double, 2>{xd * scale, yd * scale};
    }
  }
  return fail(Errc::NotUsable,
              "RadialDistortion::undistort: no convergence at distorted radius " + std::to_string(rd));
}

BenchGeometryParams BenchGeometryParams::paperDefaults() {
  BenchGeometryParams p;
  p.focalPx = *focalLengthPx(20.0, 1024);
  return p;
}

Result<BenchGeometryParams> BenchGeometryParams::fromOptics(const SensorOptics& optics,
                                                            ImageAxisSigns signs) {
  const auto focal = focalLengthPx(optics.fieldOfViewDeg, optics.detectorPx);
  if (!focal) return tl::unexpected(focal.error());
  BenchGeometryParams g;
  g.focalPx = *focal;
  g.principalXPx = optics.principalXPx;
  g.principalYPx = optics.principalYPx;
  g.signX = signs.x;
  g.signY = signs.y;
  g.mountXDeg = optics.mountXDeg;
  g.mountYDeg = optics.mountYDeg;
  g.mountZDeg = optics.mountZDeg;
  g.collimatorAzimuthDeg = optics.collimatorAzimuthDeg;
  g.collimatorElevationDeg = optics.collimatorElevationDeg;
  g.distortion = optics.distortion;
  g.widthPx = optics.detectorPx;
  g.heightPx = optics.detectorPx;
  return g;
}

Result<BenchGeometry> BenchGeometry::create(const BenchGeometryParams& p) {
  if (!finite(p.focalPx) || p.focalPx <= 0.0)
    return fail(Errc::InvalidArgument, "BenchGeometry: focal length " + std::to_string(p.focalPx) +
                                           " px must be positive and finite");
  if (!finite(p.principalXPx) || !finite(p.principalYPx))
    return fail(Errc::InvalidArgument, "BenchGeometry: principal point is not finite");
  if ((p.signX != 1 && p.signX != -1) || (p.signY != 1 && p.signY != -1))
    return fail(Errc::InvalidArgument, "BenchGeometry: axis signs must be +1 or -1 (signX " +
                                           std::to_string(p.signX) + ", signY " + std::to_string(p.signY) +
                                           ")");
  const std::array<std::pair<const char*, double>, 5> small{
      {{"mountXDeg", p.mountXDeg},
       {"mountYDeg", p.mountYDeg},
       {"mountZDeg", p.mountZDeg},
       {"collimatorAzimuthDeg", p.collimatorAzimuthDeg},
       {"collimatorElevationDeg", p.collimatorElevationDeg}}};
  for (const auto& [name, value] : small) {
    if (!finite(value) || std::abs(value) > kMaxSmallAngleDeg)
      return fail(Errc::InvalidArgument, std::string("BenchGeometry: ") + name + " = " +
                                             std::to_string(value) +
                                             " deg is not a small finite angle (|.| <= 5 deg)");
  }
  if (!finite(p.distortion.k1) || !finite(p.distortion.k2) || std::abs(p.distortion.k1) > 1.0 ||
      std::abs(p.distortion.k2) > 1.0)
    return fail(Errc::InvalidArgument,
                "BenchGeometry: distortion coefficients k1 = " + std::to_string(p.distortion.k1) +
                    ", k2 = " + std::to_string(p.distortion.k2) + " must be finite with |k| <= 1");
  if (p.widthPx <= 0 || p.heightPx <= 0)
    return fail(Errc::InvalidArgument, "BenchGeometry: detector size must be positive");
  // The distortion must stay monotonic out to the detector's corners, or the inverse is ambiguous.
  const double cornerR = std::hypot(std::max(p.principalXPx, p.widthPx - p.principalXPx),
                                    std::max(p.principalYPx, p.heightPx - p.principalYPx)) /
                         p.focalPx;
  for (int i = 0; i <= 20; ++i) {
    const double r2 = std::pow(cornerR * i / 20.0, 2);
    if (1.0 + 3.0 * p.distortion.k1 * r2 + 5.0 * p.distortion.k2 * r2 * r2 <= 0.0)
      return fail(Errc::InvalidArgument, "BenchGeometry: distortion is not monotonic inside the detector");
  }
  return BenchGeometry(p);
}

BenchGeometry::BenchGeometry(const BenchGeometryParams& params) : params_(params) {
  mount_ = mul(rotZ(params.mountZDeg * kDegToRad),
               mul(rotY(params.mountYDeg * kDegToRad), rotX(params.mountXDeg * kDegToRad)));
  collimator_ = rotate(
      mul(rotY(params.collimatorAzimuthDeg * kDegToRad), rotX(params.collimatorElevationDeg * kDegToRad)),
      Vec3{0.0, 0.0, 1.0});
}

Result<ImagePoint> BenchGeometry::imagePoint(double outerDeg, double innerDeg) const {
  if (!finite(outerDeg) || !finite(innerDeg))
    return fail(Errc::InvalidArgument, "BenchGeometry::imagePoint: turntable angles are not finite");
  const Vec3 inOuter = rotateBack(rotY(outerDeg * kDegToRad), collimator_);
  const Vec3 inInner = rotateBack(rotX(innerDeg * kDegToRad), inOuter);
  const Vec3 u = rotate(mount_, inInner);
  if (u[2] <= std::cos(kMaxFieldAngleDeg * kDegToRad))
    return fail(Errc::InvalidArgument,
                "BenchGeometry::imagePoint: star at outer " + std::to_string(outerDeg) + " deg, inner " +
                    std::to_string(innerDeg) + " deg is more than 60 deg off the boresight");
  const double xn = -params_.signX * u[0] / u[2];
  const double yn = params_.signY * u[1] / u[2];
  const auto d = params_.distortion.distort(xn, yn);
  return ImagePoint{params_.principalXPx + params_.focalPx * d[0],
                    params_.principalYPx + params_.focalPx * d[1]};
}

Result<double> BenchGeometry::fieldAngleDeg(double xPx, double yPx) const {
  if (!finite(xPx) || !finite(yPx))
    return fail(Errc::InvalidArgument, "BenchGeometry::fieldAngleDeg: detector point is not finite");
  const auto n = params_.distortion.undistort((xPx - params_.principalXPx) / params_.focalPx,
                                              (yPx - params_.principalYPx) / params_.focalPx);
  if (!n) return tl::unexpected(n.error());
  return std::atan(std::hypot((*n)[0], (*n)[1])) * kRadToDeg;
}

Result<TurntableAngles> BenchGeometry::anglesForImagePoint(double xPx, double yPx) const {
  if (!finite(xPx) || !finite(yPx))
    return fail(Errc::InvalidArgument, "BenchGeometry::anglesForImagePoint: detector point is not finite");
  const auto n = params_.distortion.undistort((xPx - params_.principalXPx) / params_.focalPx,
                                              (yPx - params_.principalYPx) / params_.focalPx);
  if (!n) return tl::unexpected(n.error());
  const Vec3 s{-params_.signX * (*n)[0], params_.signY * (*n)[1], 1.0};
  const double norm = std::sqrt(s[0] * s[0] + s[1] * s[1] + s[2] * s[2]);
  const Vec3 ui = rotateBack(mount_, Vec3{s[0] / norm, s[1] / norm, s[2] / norm});
  // Ry(outer)^T u_c = Rx(inner) u_i; the y component is untouched by Ry, which fixes inner:
  // uy cos(inner) - uz sin(inner) = u_c,y.
  const double rYZ = std::hypot(ui[1], ui[2]);
  const double ratio = collimator_[1] / rYZ;
  if (!(std::abs(ratio) <= 1.0))
    return fail(Errc::NotUsable,
                "BenchGeometry::anglesForImagePoint: no turntable angles image the star at (" +
                    std::to_string(xPx) + ", " + std::to_string(yPx) + ")");
  const double psi = std::atan2(ui[2], ui[1]);
  const double a1 = wrapPi(std::acos(ratio) - psi);
  const double a2 = wrapPi(-std::acos(ratio) - psi);
  const double inner = std::abs(a1) <= std::abs(a2) ? a1 : a2;
  const Vec3 w = rotate(rotX(inner), ui);
  // Ry(outer) turns the xz-plane angle atan2(x, z) by +outer.
  const double outer = wrapPi(std::atan2(collimator_[0], collimator_[2]) - std::atan2(w[0], w[2]));
  return TurntableAngles{outer * kRadToDeg, inner * kRadToDeg};
}

}  // namespace sb::analysis
