#include "analysis/centroid.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "analysis/enum_names.h"

namespace sb::analysis {

namespace {

template <class Grey>
bool viewIsValid(const BasicImageView<Grey>& view) noexcept {
  return view.width >= 1 && view.height >= 1 &&
         view.grey.size() == static_cast<std::size_t>(view.width) * static_cast<std::size_t>(view.height);
}

// One pass for both weightings: `square` selects w^2. Sums are taken in coordinates relative to
// the window's first pixel, so a window far from the origin loses no precision.
template <class Grey>
Centroid weightedCentroid(const BasicImageView<Grey>& view, const CogOptions& options, bool square) noexcept {
  Centroid out;
  if (!viewIsValid(view)) return out;
  if (!std::isfinite(options.threshold)) {
    out.status = CentroidStatus::NonFiniteInput;
    return out;
  }
  const bool subtract = options.convention == ThresholdConvention::Subtract;
  double sumW = 0.0;
  double sumWx = 0.0;
  double sumWy = 0.0;
  double greySum = 0.0;
  double peak = -HUGE_VAL;
  int count = 0;
  for (int row = 0; row < view.height; ++row) {
    const Grey* line = view.grey.data() + static_cast<std::size_t>(row) * view.width;
    for (int col = 0; col < view.width; ++col) {
      const double g = static_cast<double>(line[col]);
      if (!std::isfinite(g)) {
        out.status = CentroidStatus::NonFiniteInput;
        return out;
      }
      peak = std::max(peak, g);
      if (g < options.threshold) continue;
      double w = subtract ? g - options.threshold : g;
      if (square) w *= w;
      sumW += w;
      sumWx += w * col;
      sumWy += w * row;
      greySum += g;
      ++count;
    }
  }
  out.peak = peak;
  out.greySum = greySum;
  out.pixelCount = count;
  if (count == 0) {
    out.status = CentroidStatus::NoPixelAboveThreshold;
    return out;
  }
  if (!(sumW > 0.0)) {
    out.status = CentroidStatus::ZeroWeight;
    return out;
  }
  const double x = sumWx / sumW;
  const double y = sumWy / sumW;
  if (!std::isfinite(x) || !std::isfinite(y)) {
    out.status = CentroidStatus::NonFiniteInput;  // overflow of huge grey levels
    return out;
  }
  out.xPx = view.col0 + x;
  out.yPx = view.row0 + y;
  out.status = CentroidStatus::Ok;
  return out;
}

}  // namespace

constexpr EnumNames<CentroidStatus, 8> kCentroidStatusDescriptions{{
    {CentroidStatus::Ok, "ok"},
    {CentroidStatus::InvalidView, "image view is empty or its grey buffer has the wrong size"},
    {CentroidStatus::NonFiniteInput, "a grey level or option is not finite"},
    {CentroidStatus::NoPixelAboveThreshold, "no pixel at or above the threshold"},
    {CentroidStatus::ZeroWeight, "the weights of the pixels above the threshold sum to zero"},
    {CentroidStatus::FitDidNotConverge, "the Gaussian fit did not converge"},
    {CentroidStatus::FitDegenerate,
     "the Gaussian fit is degenerate (too few pixels, singular, or non-positive sigma/amplitude)"},
    {CentroidStatus::OutsideWindow, "the fitted centre lies outside the window"},
}};
static_assert(listsEveryEnumerator(kCentroidStatusDescriptions));

std::string_view describe(CentroidStatus status) noexcept {
  return nameOf(kCentroidStatusDescriptions, status, "unknown centroid status");
}

Centroid centreOfGravity(const ImageView& view, const CogOptions& options) noexcept {
  return weightedCentroid(view, options, false);
}
Centroid centreOfGravity(const ImageViewU16& view, const CogOptions& options) noexcept {
  return weightedCentroid(view, options, false);
}
Centroid squaredWeightedCentroid(const ImageView& view, const CogOptions& options) noexcept {
  return weightedCentroid(view, options, true);
}
Centroid squaredWeightedCentroid(const ImageViewU16& view, const CogOptions& options) noexcept {
  return weightedCentroid(view, options, true);
}

GaussFit gaussianFit(const ImageView& view, const GaussFitOptions& options) noexcept {
  GaussFit out;
  if (!viewIsValid(view)) return out;
  if (options.maxIterations < 1 || !std::isfinite(options.tolerancePx)) {
    out.status = CentroidStatus::NonFiniteInput;
    return out;
  }
  const int n = view.width * view.height;
  double minGrey = HUGE_VAL;
  double maxGrey = -HUGE_VAL;
  for (double g : view.grey) {
    if (!std::isfinite(g)) {
      out.status = CentroidStatus::NonFiniteInput;
      return out;
    }
    minGrey = std::min(minGrey, g);
    maxGrey = std::max(maxGrey, g);
  }
  out.peak = maxGrey;
  out.pixelCount = n;
  for (double g : view.grey) out.greySum += g;
  if (n < 6 || !(maxGrey > minGrey)) {
    out.status = CentroidStatus::FitDegenerate;
    return out;
  }

  // Start: moments of grey - min, in window-relative coordinates.
  double sw = 0.0, sx = 0.0, sy = 0.0, sxx = 0.0;
  for (int row = 0; row < view.height; ++row) {
    for (int col = 0; col < view.width; ++col) {
      const double w = view.grey[static_cast<std::size_t>(row) * view.width + col] - minGrey;
      sw += w;
      sx += w * col;
      sy += w * row;
      sxx += w * (col * col + row * row);
    }
  }
  using Vec5 = Eigen::Matrix<double, 5, 1>;
  using Mat5 = Eigen::Matrix<double, 5, 5>;
  const double mx = sx / sw;
  const double my = sy / sw;
  const double var = std::max(0.5 * (sxx / sw - mx * mx - my * my), 0.09);
  Vec5 p;
  p << maxGrey - minGrey, mx, my, std::min(std::sqrt(var), double(std::max(view.width, view.height))),
      minGrey;

  auto evaluate = [&](const Vec5& q, Mat5* jtj, Vec5* jtr) {
    double cost = 0.0;
    if (jtj) jtj->setZero();
    if (jtr) jtr->setZero();
    const double s2 = q[3] * q[3];
    for (int row = 0; row < view.height; ++row) {
      for (int col = 0; col < view.width; ++col) {
        const double dx = col - q[1];
        const double dy = row - q[2];
        const double rho2 = dx * dx + dy * dy;
        const double e = std::exp(-rho2 / (2.0 * s2));
        const double r = q[0] * e + q[4] - view.grey[static_cast<std::size_t>(row) * view.width + col];
        cost += r * r;
        if (jtj) {
          Vec5 j;
          j << e, q[0] * e * dx / s2, q[0] * e * dy / s2, q[0] * e * rho2 / (s2 * q[3]), 1.0;
          jtj->noalias() += j * j.transpose();
          *jtr += j * r;
        }
      }
    }
    return cost;
  };

  Mat5 jtj;
  Vec5 jtr;
  double cost = evaluate(p, &jtj, &jtr);
  double lambda = 1e-3;
  bool converged = false;
  int iter = 0;
  for (; iter < options.maxIterations && !converged; ++iter) {
    Mat5 a = jtj;
    for (int k = 0; k < 5; ++k) a(k, k) += lambda * std::max(jtj(k, k), 1e-12);
    const Vec5 step = a.ldlt().solve(-jtr);
    if (!step.allFinite()) break;
    const Vec5 trial = p + step;
    const double trialCost = evaluate(trial, nullptr, nullptr);
    const double move = std::hypot(step[1], step[2]);
    if (std::isfinite(trialCost) && trialCost <= cost) {
      p = trial;
      cost = evaluate(p, &jtj, &jtr);
      lambda = std::max(lambda / 3.0, 1e-12);
      converged = move < options.tolerancePx;
    } else {
      lambda *= 4.0;
      // A rejected step this small means the centre already sits at the minimum.
      converged = move < options.tolerancePx || lambda > 1e16;
    }
  }
  out.iterations = iter;
  out.amplitude = p[0];
  out.sigmaPx = std::fabs(p[3]);
  out.background = p[4];
  if (!p.allFinite() || !(out.amplitude > 0.0) || !(out.sigmaPx > 0.0)) {
    out.status = CentroidStatus::FitDegenerate;
    return out;
  }
  if (!converged) {
    out.status = CentroidStatus::FitDidNotConverge;
    return out;
  }
  if (p[1] < -0.5 || p[1] > view.width - 0.5 || p[2] < -0.5 || p[2] > view.height - 0.5) {
    out.status = CentroidStatus::OutsideWindow;
    return out;
  }
  out.xPx = view.col0 + p[1];
  out.yPx = view.row0 + p[2];
  out.status = CentroidStatus::Ok;
  return out;
}

}  // namespace sb::analysis
