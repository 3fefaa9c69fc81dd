#pragma once
// The one-pixel-period sine model of the S-curve, delta(x) = A sin(2 pi x + phi) + B, shared by
// the analytic model (analytic_model.h, which may give A < 0 as eq. 13 does) and the fits
// (sine_fit.h, always normalised: A >= 0, phi in (-pi, pi]).
// NOTE to the analysis authors: this is the ONE definition of SineModel; do not redefine it in
// analytic_model.h or sine_fit.h, include this header. at() is defined in analytic_model.cpp,
// valueAt()/slopeAt()/maxAbsSlope() in sine_fit.cpp (at() and valueAt() are the same function).

namespace sb::analysis {

struct SineModel {
  double amplitudePx = 0.0;
  double phaseRad = 0.0;
  double offsetPx = 0.0;

  double at(double x0Px) const noexcept;
  // Same curve with amplitude >= 0 and phase in (-pi, pi].
  SineModel normalised() const noexcept;

  double valueAt(double xPx) const;
  double slopeAt(double xPx) const;  // d delta / d x (px per px)
  double maxAbsSlope() const;        // 2 pi |A|
};

}  // namespace sb::analysis
