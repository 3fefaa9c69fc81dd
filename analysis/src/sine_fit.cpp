#include "analysis/sine_fit.h"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace sb::analysis {

namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;
// Relative pivot threshold below which a design column counts as dependent: far above rounding
// (sin of x and x + integer differ by ~1e-16) and far below any design worth fitting.
constexpr double kRankThreshold = 1e-9;

double normalisePhase(double rad) {
  return rad <= -std::numbers::pi ? rad + kTwoPi : rad;
}

Status checkInputs(std::span<const double> x, std::span<const double> y, std::span<const double> w,
                   std::size_t parameters, const char* what) {
  const std::string name(what);
  if (x.empty()) return fail(Errc::InvalidArgument, name + ": no points");
  if (x.size() != y.size())
    return fail(Errc::InvalidArgument, name + ": " + std::to_string(x.size()) + " positions but " +
                                           std::to_string(y.size()) + " errors");
  if (!w.empty() && w.size() != x.size())
    return fail(Errc::InvalidArgument, name + ": " + std::to_string(w.size()) + " weights for " +
                                           std::to_string(x.size()) + " points");
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
      return fail(Errc::InvalidArgument, name + ": point " + std::to_string(i) + " is not finite");
    if (!w.empty() && !(std::isfinite(w[i]) && w[i] > 0.0))
      return fail(Errc::InvalidArgument,
                  name + ": weight of point " + std::to_string(i) + " must be positive and finite");
  }
  if (x.size() <= parameters)
    return fail(Errc::NotUsable, name + ": too few points (" + std::to_string(x.size()) + ") for " +
                                     std::to_string(parameters) + " parameters and a residual variance");
  return {};
}

struct LinearSolution {
  Eigen::VectorXd coef;
  Eigen::MatrixXd cov;
  FitQuality quality;
};

// Weighted linear least squares for the design J (n x p); cov = s^2 (J^T W J)^-1.
Result<LinearSolution> solveLinear(Eigen::MatrixXd design, std::span<const double> y,
                                   std::span<const double> w, const char* what) {
  const auto n = design.rows();
  const auto p = design.cols();
  Eigen::VectorXd rhs(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double sw = w.empty() ? 1.0 : std::sqrt(w[i]);
    design.row(i) *= sw;
    rhs(i) = sw * y[i];
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
  qr.setThreshold(kRankThreshold);
  if (qr.rank() < p)
    return fail(Errc::NotUsable, std::string(what) + ": rank-deficient design (rank " +
                                     std::to_string(qr.rank()) + " of " + std::to_string(p) +
                                     "): the positions do not cover enough distinct phases of the pixel");
  LinearSolution out;
  out.coef = qr.solve(rhs);
  const Eigen::VectorXd weightedResidual = rhs - design * out.coef;
  const double chi2 = weightedResidual.squaredNorm();
  const int dof = static_cast<int>(n - p);

  // (J^T W J)^-1 = P R^-1 R^-T P^T from J P = Q R.
  const Eigen::MatrixXd r = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>();
  const Eigen::MatrixXd rInv = r.triangularView<Eigen::Upper>().solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd inner = rInv * rInv.transpose();
  const auto perm = qr.colsPermutation();
  const Eigen::MatrixXd unscaled = perm * inner * perm.transpose();
  out.cov = (chi2 / dof) * unscaled;

  double sumW = 0.0, meanY = 0.0, ssr = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double wi = w.empty() ? 1.0 : w[i];
    sumW += wi;
    meanY += wi * y[i];
    const double ri = w.empty() ? weightedResidual(i) : weightedResidual(i) / std::sqrt(wi);
    ssr += ri * ri;
  }
  meanY /= sumW;
  double sst = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double wi = w.empty() ? 1.0 : w[i];
    sst += wi * (y[i] - meanY) * (y[i] - meanY);
  }
  FitQuality& q = out.quality;
  q.pointCount = static_cast<std::size_t>(n);
  q.degreesOfFreedom = dof;
  q.residualStdPx = std::sqrt(ssr / dof);
  q.chi2 = chi2;
  q.reducedChi2 = chi2 / dof;
  q.weighted = !w.empty();
  q.usable = true;
  // Rounding leaves a variance of order (1e-17 mean)^2 in constant data; anything below 1e-14 px
  // (relative to the level) is no S-curve.
  if (std::sqrt(sst / sumW) <= 1e-14 * std::max(1.0, std::abs(meanY))) {
    q.rSquared = 0.0;
    q.usable = false;
    q.reason = "the errors have zero variance: there is no periodic component to fit";
  } else {
    q.rSquared = 1.0 - chi2 / sst;
  }
  return out;
}

// A = hypot(s, c), phi = atan2(c, s) for s sin(theta) + c cos(theta) = A sin(theta + phi), with the
// first-order propagation of the 2 x 2 covariance of (s, c).
struct Polar {
  double amplitude = 0.0, phase = 0.0, amplitudeSe = 0.0, phaseSe = 0.0;
};
Polar toPolar(double s, double c, double varS, double varC, double covSC) {
  Polar out;
  out.amplitude = std::hypot(s, c);
  out.phase = normalisePhase(std::atan2(c, s));
  if (out.amplitude == 0.0) {
    out.amplitudeSe = std::sqrt(0.5 * (varS + varC));
    out.phaseSe = std::numbers::pi;
    return out;
  }
  const double a = out.amplitude;
  const double varA = (s * s * varS + c * c * varC + 2.0 * s * c * covSC) / (a * a);
  const double varPhi = (c * c * varS + s * s * varC - 2.0 * s * c * covSC) / (a * a * a * a);
  out.amplitudeSe = std::sqrt(std::max(0.0, varA));
  out.phaseSe = std::min(std::numbers::pi, std::sqrt(std::max(0.0, varPhi)));
  return out;
}

void judgeAmplitude(FitQuality& q, double amplitude, double amplitudeSe, const char* which) {
  if (!q.usable) return;
  if (amplitude <= amplitudeSe) {
    q.usable = false;
    q.reason = std::string(which) + " amplitude " + std::to_string(amplitude) +
               " px is not above its standard error " + std::to_string(amplitudeSe) + " px";
  }
}

}  // namespace

double SineModel::valueAt(double xPx) const {
  return amplitudePx * std::sin(kTwoPi * xPx + phaseRad) + offsetPx;
}
double SineModel::slopeAt(double xPx) const {
  return kTwoPi * amplitudePx * std::cos(kTwoPi * xPx + phaseRad);
}
double SineModel::maxAbsSlope() const {
  return kTwoPi * std::abs(amplitudePx);
}

HarmonicModel HarmonicModel::fromSine(const SineModel& sine) {
  HarmonicModel m;
  m.offsetPx = sine.offsetPx;
  m.cosPx = {sine.amplitudePx * std::sin(sine.phaseRad)};
  m.sinPx = {sine.amplitudePx * std::cos(sine.phaseRad)};
  return m;
}

double HarmonicModel::valueAt(double xPx) const {
  double v = offsetPx;
  for (std::size_t k = 0; k < cosPx.size(); ++k) {
    const double t = kTwoPi * static_cast<double>(k + 1) * xPx;
    v += cosPx[k] * std::cos(t) + sinPx[k] * std::sin(t);
  }
  return v;
}

double HarmonicModel::slopeAt(double xPx) const {
  double v = 0.0;
  for (std::size_t k = 0; k < cosPx.size(); ++k) {
    const double w = kTwoPi * static_cast<double>(k + 1);
    v += w * (-cosPx[k] * std::sin(w * xPx) + sinPx[k] * std::cos(w * xPx));
  }
  return v;
}

double HarmonicModel::maxAbsSlope() const {
  double v = 0.0;
  for (std::size_t k = 0; k < cosPx.size(); ++k)
    v += kTwoPi * static_cast<double>(k + 1) * std::hypot(cosPx[k], sinPx[k]);
  return v;
}

double evaluate(const SineModel& model, double xPx) {
  return model.valueAt(xPx);
}
double evaluate(const HarmonicModel& model, double xPx) {
  return model.valueAt(xPx);
}

Result<SineFit> fitSine(std::span<const double> xPx, std::span<const double> deltaPx,
                        std::span<const double> weightsPerPx2) {
  if (auto s = checkInputs(xPx, deltaPx, weightsPerPx2, 3, "fitSine"); !s) return tl::unexpected(s.error());
  const auto n = static_cast<Eigen::Index>(xPx.size());
  Eigen::MatrixXd design(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = kTwoPi * xPx[i];
    design(i, 0) = std::sin(t);
    design(i, 1) = std::cos(t);
    design(i, 2) = 1.0;
  }
  auto sol = solveLinear(std::move(design), deltaPx, weightsPerPx2, "fitSine");
  if (!sol) return tl::unexpected(sol.error());
  SineFit fit;
  fit.covariance = sol->cov;
  const Polar polar = toPolar(sol->coef(0), sol->coef(1), sol->cov(0, 0), sol->cov(1, 1), sol->cov(0, 1));
  fit.model = SineModel{polar.amplitude, polar.phase, sol->coef(2)};
  fit.amplitudeSePx = polar.amplitudeSe;
  fit.phaseSeRad = polar.phaseSe;
  fit.offsetSePx = std::sqrt(sol->cov(2, 2));
  fit.quality = std::move(sol->quality);
  judgeAmplitude(fit.quality, polar.amplitude, polar.amplitudeSe, "the sine");
  return fit;
}

Result<HarmonicFit> fitHarmonics(std::span<const double> xPx, std::span<const double> deltaPx, int harmonics,
                                 std::span<const double> weightsPerPx2) {
  if (harmonics < 1 || harmonics > kMaxHarmonics)
    return fail(Errc::InvalidArgument, "fitHarmonics: harmonic count " + std::to_string(harmonics) +
                                           " is outside 1.." + std::to_string(kMaxHarmonics));
  const auto p = static_cast<std::size_t>(2 * harmonics + 1);
  if (auto s = checkInputs(xPx, deltaPx, weightsPerPx2, p, "fitHarmonics"); !s)
    return tl::unexpected(s.error());
  const auto n = static_cast<Eigen::Index>(xPx.size());
  Eigen::MatrixXd design(n, static_cast<Eigen::Index>(p));
  for (Eigen::Index i = 0; i < n; ++i) {
    design(i, 0) = 1.0;
    for (int k = 1; k <= harmonics; ++k) {
      const double t = kTwoPi * k * xPx[i];
      design(i, 2 * k - 1) = std::cos(t);
      design(i, 2 * k) = std::sin(t);
    }
  }
  auto sol = solveLinear(std::move(design), deltaPx, weightsPerPx2, "fitHarmonics");
  if (!sol) return tl::unexpected(sol.error());
  HarmonicFit fit;
  fit.covariance = sol->cov;
  fit.model.offsetPx = sol->coef(0);
  fit.offsetSePx = std::sqrt(sol->cov(0, 0));
  fit.quality = std::move(sol->quality);
  for (int k = 1; k <= harmonics; ++k) {
    const int ic = 2 * k - 1, is = 2 * k;
    fit.model.cosPx.push_back(sol->coef(ic));
    fit.model.sinPx.push_back(sol->coef(is));
    const Polar polar =
        toPolar(sol->coef(is), sol->coef(ic), sol->cov(is, is), sol->cov(ic, ic), sol->cov(is, ic));
    fit.terms.push_back(HarmonicTerm{k, polar.amplitude, polar.phase, polar.amplitudeSe, polar.phaseSe});
  }
  judgeAmplitude(fit.quality, fit.terms.front().amplitudePx, fit.terms.front().amplitudeSePx,
                 "the first harmonic's");
  return fit;
}

}  // namespace sb::analysis
