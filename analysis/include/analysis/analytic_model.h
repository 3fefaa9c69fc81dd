#pragma once
// The paper's frequency-domain model of the S-curve (eq. 12-15) and its exact all-harmonic form.
// Pixel pitch T = 1; delta = x_hat - x0 (centroid minus true energy centre); pixel centres at
// integers. Everything here is computed in the Fourier domain (Poisson summation) and never from
// pixel_model.h's image-domain summation, so the two check each other.
//
// One harmonic (eq. 13-14): for a sensitive area whose x-marginal is a single interval of width L
// centred at m (offset from the pixel centre), H(w) = exp(-2 (pi sigma w)^2) sin(pi w L) / (pi w) and
//   delta(x0) ~= A sin(2 pi x0 + phi) + B,  A = H'(1) / (pi H(0)),  phi = -2 pi m,  B = -m.
// Right (m = (1-FF)/2): phi = -pi(1-FF), B = -(1-FF)/2 (the paper). Left: phi = +pi(1-FF),
// B = +(1-FF)/2. Full, Top, Bottom (x-marginal = the whole width) and CentredSquare (width sqrt(FF)):
// phi = 0, B = 0. For the L-shape the x-marginal is a weighted sum of two intervals; with u its
// centroid and K(w) its transform about u, A and phi follow from the complex K'(1) (see
// docs/analysis-model.md); when K is real this reduces to the formulas above. The y axis is the
// same with the roles of the rectangles' x and y extents swapped.
//
// A is negative for these spots, as in the paper; normalised() gives the same curve with A >= 0.

#include "analysis/pixel_model.h"
#include "analysis/result.h"
#include "analysis/sine_model.h"

namespace sb::analysis {

enum class Axis { X, Y };

// SineModel: see analysis/sine_model.h (shared with sine_fit.h; defined once).

// The one-harmonic model along `axis` for a Gaussian spot of radius sigma (px). sigma must be
// finite and > 0.
Result<SineModel> sineModel(double sigmaPx, const PixelResponse& response, Axis axis = Axis::X);

struct CentroidErrorXY {
  double dxPx = 0.0;  // x_hat - x0
  double dyPx = 0.0;  // y_hat - y0
};

// The exact centre-of-gravity error of an infinite, noise-free, threshold-free window: every
// harmonic of the Poisson sums Sum_c c g_c and Sum_c g_c, combined rectangle by rectangle so that
// non-separable areas (L-shape) are exact too. Harmonics are summed until the Gaussian factor
// exp(-2 (pi sigma k)^2) falls below 1e-30, which is refused (InvalidArgument) when sigma is so
// small that more than 100000 would be needed (sigma < about 2e-5 px).
Result<CentroidErrorXY> exactCentroidError(double x0Px, double y0Px, double sigmaPx,
                                           const PixelResponse& response);

}  // namespace sb::analysis
