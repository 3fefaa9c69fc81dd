#pragma once
// Centroiders on a window of an image. Coordinates as in pixel_model.h: pixel (col, row) is at
// (col, row). Nothing here allocates, throws or lets a NaN out: every answer carries a status, and
// x/y are only meaningful when usable().
//
// Centre of gravity (the sensor's on-board algorithm, paper eq. 2): over the pixels whose grey is
// at or above the threshold, x = sum(w x) / sum(w) with
//   Raw       w = grey               (the sensor's convention: background not subtracted)
//   Subtract  w = grey - threshold
// The squared-weighted variant uses w^2 with the same two conventions.
// The Gaussian fit is a Levenberg-Marquardt least-squares fit of a point-sampled 2-D Gaussian
// A exp(-((x-xc)^2 + (y-yc)^2) / (2 s^2)) + b to every pixel of the window (no threshold).

#include <cstdint>
#include <span>
#include <string_view>

namespace sb::analysis {

enum class CentroidStatus {
  Ok,
  InvalidView,            // width/height < 1 or a grey span of the wrong size
  NonFiniteInput,         // a grey level or option is NaN or infinite
  NoPixelAboveThreshold,  // no pixel at or above the threshold
  ZeroWeight,             // pixels pass but their weights sum to <= 0
  FitDidNotConverge,      // the Gaussian fit ran out of iterations
  FitDegenerate,          // too few pixels, singular normal equations, or a non-positive sigma/amplitude
  OutsideWindow,          // the fitted centre lies outside the window
};

std::string_view describe(CentroidStatus status) noexcept;
constexpr bool usable(CentroidStatus status) noexcept {
  return status == CentroidStatus::Ok;
}

// A borrowed view of a width x height window, row by row, whose first pixel is (col0, row0).
template <class Grey>
struct BasicImageView {
  int col0 = 0;
  int row0 = 0;
  int width = 0;
  int height = 0;
  std::span<const Grey> grey;
};
using ImageView = BasicImageView<double>;
using ImageViewU16 = BasicImageView<std::uint16_t>;

struct Centroid {
  double xPx = 0.0;
  double yPx = 0.0;
  double greySum = 0.0;  // sum of the grey of the pixels used (raw grey, either convention)
  double peak = 0.0;     // the largest grey level in the view
  int pixelCount = 0;    // pixels used (at or above the threshold; all pixels for the fit)
  CentroidStatus status = CentroidStatus::InvalidView;

  bool usable() const noexcept { return analysis::usable(status); }
};

enum class ThresholdConvention { Raw, Subtract };

struct CogOptions {
  double threshold = 0.0;  // pixels with grey >= threshold take part
  ThresholdConvention convention = ThresholdConvention::Raw;
};

Centroid centreOfGravity(const ImageView& view, const CogOptions& options = {}) noexcept;
Centroid centreOfGravity(const ImageViewU16& view, const CogOptions& options = {}) noexcept;
Centroid squaredWeightedCentroid(const ImageView& view, const CogOptions& options = {}) noexcept;
Centroid squaredWeightedCentroid(const ImageViewU16& view, const CogOptions& options = {}) noexcept;

struct GaussFitOptions {
  int maxIterations = 100;
  double tolerancePx = 1e-10;  // converged when a step moves the centre by less than this
};

struct GaussFit : Centroid {
  double amplitude = 0.0;
  double sigmaPx = 0.0;
  double background = 0.0;
  int iterations = 0;
};

// Needs at least 6 pixels (5 parameters). Started from the raw-grey centre of gravity.
GaussFit gaussianFit(const ImageView& view, const GaussFitOptions& options = {}) noexcept;

}  // namespace sb::analysis
