#include "analysis/analytic_model.h"

#include <cmath>
#include <complex>
#include <numbers>
#include <string>

namespace sb::analysis {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kMaxHarmonics = 100000;

struct Interval {
  double lo = -0.5;
  double hi = 0.5;
  double height = 1.0;  // extent of the rectangle along the other axis
};

Interval intervalOf(const PixelRect& r, Axis axis) noexcept {
  return axis == Axis::X ? Interval{r.x0, r.x1, r.y1 - r.y0} : Interval{r.y0, r.y1, r.x1 - r.x0};
}

// sin(pi w L) / (pi w) and its derivative in w, at w > 0.
double boxTransform(double w, double len) noexcept {
  return std::sin(kPi * w * len) / (kPi * w);
}
double boxTransformDerivative(double w, double len) noexcept {
  return (kPi * w * len * std::cos(kPi * w * len) - std::sin(kPi * w * len)) / (kPi * w * w);
}

Status checkSigma(double sigmaPx) {
  if (!std::isfinite(sigmaPx) || !(sigmaPx > 0.0))
    return fail(Errc::InvalidArgument, "sigma must be finite and > 0 px, got " + std::to_string(sigmaPx));
  return {};
}

// The Poisson sums of one interval of the pixel response along one axis, at true position t0:
//   sum0 = Sum_c X(c),   moment = Sum_c (c - t0) X(c),   X(c) = Int_{c+lo}^{c+hi} G(u - t0) du.
// moment is formed directly (not as sum1 - t0 sum0) so that it keeps its digits.
struct PoissonSums {
  double sum0 = 0.0;
  double moment = 0.0;
};

PoissonSums poissonSums(double t0, double sigmaPx, const Interval& iv, int harmonics) noexcept {
  const double len = iv.hi - iv.lo;
  const double m = 0.5 * (iv.lo + iv.hi);
  const double a = 2.0 * kPi * kPi * sigmaPx * sigmaPx;
  double sum0 = len;
  double sineSum = 0.0;
  for (int k = 1; k <= harmonics; ++k) {
    const double w = static_cast<double>(k);
    const double g = std::exp(-a * w * w);
    const double h = g * boxTransform(w, len);
    const double dh = g * (-2.0 * a * w * boxTransform(w, len) + boxTransformDerivative(w, len));
    const double theta = 2.0 * kPi * w * (m - t0);
    sum0 += 2.0 * h * std::cos(theta);
    sineSum += dh * std::sin(theta);
  }
  return PoissonSums{sum0, -m * sum0 - sineSum / kPi};
}

}  // namespace

double SineModel::at(double x0Px) const noexcept {
  return amplitudePx * std::sin(2.0 * kPi * x0Px + phaseRad) + offsetPx;
}

SineModel SineModel::normalised() const noexcept {
  SineModel out = *this;
  if (out.amplitudePx < 0.0) {
    out.amplitudePx = -out.amplitudePx;
    out.phaseRad += kPi;
  }
  // Wrap into (-pi, pi].
  out.phaseRad = std::remainder(out.phaseRad, 2.0 * kPi);
  if (out.phaseRad <= -kPi) out.phaseRad += 2.0 * kPi;
  return out;
}

Result<SineModel> sineModel(double sigmaPx, const PixelResponse& response, Axis axis) {
  if (auto ok = checkSigma(sigmaPx); !ok) return tl::unexpected(ok.error());
  // The response's marginal along `axis`: Sum_j height_j * box_j. Its area is FF, its centroid u.
  double area = 0.0;
  double firstMoment = 0.0;
  for (int j = 0; j < response.rectCount(); ++j) {
    const Interval iv = intervalOf(response.rects()[j], axis);
    const double len = iv.hi - iv.lo;
    area += iv.height * len;
    firstMoment += iv.height * len * 0.5 * (iv.lo + iv.hi);
  }
  const double u = firstMoment / area;
  // K(w) = G(w) Sum_j height_j exp(2 pi i w d_j) box_j(w), d_j = m_j - u; we need K'(1).
  using Complex = std::complex<double>;
  const double a = 2.0 * kPi * kPi * sigmaPx * sigmaPx;
  const double g1 = std::exp(-a);
  const double dg1 = -2.0 * a * g1;
  Complex s1{0.0, 0.0};
  Complex ds1{0.0, 0.0};
  for (int j = 0; j < response.rectCount(); ++j) {
    const Interval iv = intervalOf(response.rects()[j], axis);
    const double len = iv.hi - iv.lo;
    const double d = 0.5 * (iv.lo + iv.hi) - u;
    const Complex phase = std::polar(1.0, 2.0 * kPi * d);
    const double box = boxTransform(1.0, len);
    s1 += iv.height * phase * box;
    ds1 += iv.height * phase * Complex(boxTransformDerivative(1.0, len), 2.0 * kPi * d * box);
  }
  const Complex dk1 = dg1 * s1 + g1 * ds1;
  // delta ~= -u + ar sin(psi) + ai cos(psi), psi = 2 pi (x0 - u).
  const double ar = dk1.real() / (kPi * area);
  const double ai = -dk1.imag() / (kPi * area);
  SineModel model;
  double beta = 0.0;
  if (ar != 0.0) {
    model.amplitudePx = std::copysign(std::hypot(ar, ai), ar);
    beta = std::atan(ai / ar);
  } else {
    model.amplitudePx = ai;
    beta = 0.5 * kPi;
  }
  model.phaseRad = -2.0 * kPi * u + beta;
  model.offsetPx = -u;
  return model;
}

Result<CentroidErrorXY> exactCentroidError(double x0Px, double y0Px, double sigmaPx,
                                           const PixelResponse& response) {
  if (auto ok = checkSigma(sigmaPx); !ok) return tl::unexpected(ok.error());
  if (!std::isfinite(x0Px) || !std::isfinite(y0Px))
    return fail(Errc::InvalidArgument, "spot position must be finite");
  const double a = 2.0 * kPi * kPi * sigmaPx * sigmaPx;
  const double harmonics = std::ceil(std::sqrt(69.0 / a));  // exp(-69) ~ 1e-30
  if (harmonics > kMaxHarmonics)
    return fail(Errc::InvalidArgument, "sigma " + std::to_string(sigmaPx) +
                                           " px is too small for the harmonic sum (needs more than " +
                                           std::to_string(kMaxHarmonics) + " harmonics)");
  const int k = static_cast<int>(harmonics);
  double total = 0.0;
  double momentX = 0.0;
  double momentY = 0.0;
  for (int j = 0; j < response.rectCount(); ++j) {
    const PixelRect& r = response.rects()[j];
    const PoissonSums sx = poissonSums(x0Px, sigmaPx, Interval{r.x0, r.x1, 1.0}, k);
    const PoissonSums sy = poissonSums(y0Px, sigmaPx, Interval{r.y0, r.y1, 1.0}, k);
    total += sx.sum0 * sy.sum0;
    momentX += sx.moment * sy.sum0;
    momentY += sy.moment * sx.sum0;
  }
  if (!(total > 0.0))
    return fail(Errc::NotUsable, "exact centroid: the spot's collected energy is not positive");
  return CentroidErrorXY{momentX / total, momentY / total};
}

}  // namespace sb::analysis
