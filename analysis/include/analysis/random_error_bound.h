#pragma once
// The random error's Cramer-Rao bound beside the measured one (issue 8, "Random error").
//
// The measured random error (statistics.h) is the mean over positions of each position's sample
// std; positions fall at random sub-pixel phases. The bound here is therefore the CRLB of crlb.h
// averaged the same way: sigma_x(x0, y0) over a phaseSteps x phaseSteps lattice of sub-pixel
// positions of one pixel, mean (and range) per axis. Inputs are plain photometric parameters, as a
// simulated sensor knows them or a real sensor's bench file gives them (gain, read noise, PSF
// width). The bound is for an unbiased estimator with known energy, sigma and background; a
// centre of gravity with a threshold is biased (its S-curve) and wastes information, so the ratio
// measured / bound is normally above 1 (the lab's 0.0036 px against the bound shows how far).

#include "analysis/pixel_model.h"
#include "analysis/result.h"

namespace sb::analysis {

struct PhotometricParams {
  double signalElectrons = 0.0;      // total star signal on a detector of full pixels
  double sigmaPx = 0.5;              // Gaussian PSF radius
  double backgroundElectrons = 0.0;  // mean per pixel
  double readNoiseElectrons = 0.0;   // rms per pixel (read and dark noise together)
  SensitiveArea area = SensitiveArea::Full;
  double fillFactor = 1.0;
  int windowSidePx = 5;  // odd: the centroid window
  int phaseSteps = 8;    // sub-pixel lattice per axis (>= 1)

  // From grey-level figures (DN): signal, read noise and background times electrons per DN.
  static PhotometricParams fromGrey(double signalGrey, double electronsPerGrey, double readNoiseGrey,
                                    double backgroundGrey, double sigmaPx);
  Status validate() const;
};

struct RandomErrorBound {
  double meanXPx = 0.0;  // mean over the sub-pixel lattice
  double meanYPx = 0.0;
  double minXPx = 0.0;
  double maxXPx = 0.0;
  double minYPx = 0.0;
  double maxYPx = 0.0;
  int positions = 0;
};

Result<RandomErrorBound> randomErrorBound(const PhotometricParams& params);

struct RandomErrorVsBound {
  double measuredXPx = 0.0;
  double measuredYPx = 0.0;
  double boundXPx = 0.0;
  double boundYPx = 0.0;
  double ratioX = 0.0;  // measured / bound
  double ratioY = 0.0;
};

// Refuses non-finite or negative measurements and a bound that is not positive.
Result<RandomErrorVsBound> compareWithBound(double measuredXPx, double measuredYPx,
                                            const RandomErrorBound& bound);

}  // namespace sb::analysis
