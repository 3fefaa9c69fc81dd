#pragma once
// Cramer-Rao lower bound of a star centroid on a pixelated detector.
//
// Model: pixel i of the window has mean signal mu_i (electrons) from the pixel-integrated Gaussian
// of pixel_model.h, and its reading has variance v_i = mu_i + b + r^2 (shot noise of the signal,
// of a background of b electrons per pixel, and read noise r electrons rms) - the usual
// shifted-Poisson model, exact Poisson when r = 0. The Fisher information of the position is
//   F_jk = Sum_i (d mu_i / d theta_j)(d mu_i / d theta_k) / v_i,   theta = (x0, y0),
// with the derivatives in closed form (Gaussian density at the sensitive rectangles' edges). The
// spot's energy, sigma and the background are taken as known; the bound is sqrt of the diagonal
// of F^-1. Well sampled and shot-noise limited it tends to sqrt(sigma^2 + 1/12) / sqrt(N) for N
// collected electrons.

#include "analysis/pixel_model.h"
#include "analysis/result.h"

namespace sb::analysis {

struct CrlbSetup {
  double x0Px = 0.0;
  double y0Px = 0.0;
  double sigmaPx = 0.5;
  double signalElectrons = 1000.0;   // total on a detector of full pixels (before fill-factor loss)
  double backgroundElectrons = 0.0;  // mean per pixel
  double readNoiseElectrons = 0.0;   // rms per pixel
};

struct Crlb {
  double sigmaXPx = 0.0;
  double sigmaYPx = 0.0;
  double fisherXX = 0.0;  // 1/px^2
  double fisherXY = 0.0;
  double fisherYY = 0.0;
  double collectedElectrons = 0.0;  // signal inside the window's sensitive areas
};

// Refused (InvalidArgument) for non-finite or out-of-range inputs; NotUsable when the window
// carries no position information (singular Fisher matrix).
Result<Crlb> centroidCrlb(const CrlbSetup& setup, const PixelResponse& response, const PixelWindow& window);

}  // namespace sb::analysis
