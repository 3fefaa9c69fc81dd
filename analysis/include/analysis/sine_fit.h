#pragma once
// Least-squares fits of the S-curve error delta against the true (sub-pixel) position x, with one
// pixel as the period (pixel centres at integers):
//   sine model      delta = A sin(2 pi x + phi) + B                     (the paper's eq. 14 / 16)
//   harmonic model  delta = B + sum_k (a_k cos 2 pi k x + b_k sin 2 pi k x),  k = 1..K
// Both are linear in their coefficients, so they are solved exactly (column-pivoting QR).
// The sine fit solves for a = A cos(phi) (coefficient of sin 2 pi x), b = A sin(phi) (of cos 2 pi x)
// and B; A = hypot(a, b) >= 0 and phi = atan2(b, a) in (-pi, pi] (the paper's normalisation).
// Harmonic k is also given as A_k sin(2 pi k x + phi_k): A_k = hypot(a_k, b_k), phi_k = atan2(a_k, b_k),
// so harmonic 1 of a harmonic fit equals the sine fit.
//
// Standard errors come from cov = s^2 (J^T W J)^-1 with s^2 = chi2 / (n - p) (weights are relative:
// their scale does not change the errors), propagated to A and phi to first order.
//
// Failure policy: input from which no finite answer can be computed is refused with an error
// (empty, sizes differ, non-finite x / delta / weight, weight <= 0, too few points for the
// parameters plus one degree of freedom, a rank-deficient design such as all x at one phase).
// A fit that was computed but must not be trusted comes back with usable = false and the reason
// (amplitude below its own standard error, data with zero variance).

#include <Eigen/Core>
#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "analysis/sine_model.h"

namespace sb::analysis {

// SineModel (A >= 0, phi in (-pi, pi] for every fit result): see analysis/sine_model.h, shared
// with analytic_model.h and defined once.

struct HarmonicModel {
  double offsetPx = 0.0;      // B
  std::vector<double> cosPx;  // a_k, index k - 1
  std::vector<double> sinPx;  // b_k, index k - 1

  static HarmonicModel fromSine(const SineModel& sine);
  int harmonics() const { return static_cast<int>(cosPx.size()); }
  double valueAt(double xPx) const;
  double slopeAt(double xPx) const;
  double maxAbsSlope() const;  // sum_k 2 pi k A_k, an upper bound of |d delta / d x|
};

double evaluate(const SineModel& model, double xPx);
double evaluate(const HarmonicModel& model, double xPx);

struct FitQuality {
  std::size_t pointCount = 0;
  int degreesOfFreedom = 0;    // n - p
  double residualStdPx = 0.0;  // sqrt(sum r^2 / (n - p)), unweighted residuals
  double chi2 = 0.0;           // sum w r^2 (= sum r^2 when unweighted)
  double reducedChi2 = 0.0;    // chi2 / (n - p)
  double rSquared = 0.0;       // 1 - SSR/SST (weighted); 0 when the data have zero variance
  bool weighted = false;
  bool usable = false;
  std::string reason;  // why not usable; empty when usable
};

struct SineFit {
  SineModel model;
  double amplitudeSePx = 0.0;
  double phaseSeRad = 0.0;  // pi when A = 0 (the phase is then undetermined)
  double offsetSePx = 0.0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // of (a, b, B)
  FitQuality quality;
};

struct HarmonicTerm {
  int order = 1;
  double amplitudePx = 0.0;
  double phaseRad = 0.0;  // A_k sin(2 pi k x + phi_k)
  double amplitudeSePx = 0.0;
  double phaseSeRad = 0.0;
};

struct HarmonicFit {
  HarmonicModel model;
  std::vector<HarmonicTerm> terms;  // k = 1..K
  double offsetSePx = 0.0;
  Eigen::MatrixXd covariance;  // of (B, a_1, b_1, a_2, b_2, ...)
  FitQuality quality;
};

inline constexpr int kMaxHarmonics = 32;

// weightsPerPx2: empty for an unweighted fit, else one weight per point (typically 1 / std^2).
Result<SineFit> fitSine(std::span<const double> xPx, std::span<const double> deltaPx,
                        std::span<const double> weightsPerPx2 = {});
Result<HarmonicFit> fitHarmonics(std::span<const double> xPx, std::span<const double> deltaPx, int harmonics,
                                 std::span<const double> weightsPerPx2 = {});

}  // namespace sb::analysis
