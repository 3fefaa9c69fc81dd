#pragma once
// What `starbench model scurve` prints, as a pure function: the analytic S-curve of the paper's
// model next to the curve obtained by rendering the spot pixel by pixel and centroiding it.
//
// By default the simulation works under the analytic model's own assumptions (a window large
// enough that truncation is below 1e-15 px, no threshold, no noise, no saturation, no
// quantisation); each option adds one effect. The spot moves along x: x0 = 0.02 i, i = 0..50, at
// fixed y0. The window is centred on the pixel nearest the spot, (floor(x0 + 0.5), floor(y0 + 0.5)),
// as a sensor centres its window on the brightest pixel.
//
// Option messages use the command-line names (--sigma, --side, --fill-factor, --window, --energy,
// --threshold, --convention, --background, --noise-std, --seed, --full-well, --quantise, --y0).

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/analytic_model.h"
#include "analysis/centroid.h"
#include "analysis/pixel_model.h"
#include "analysis/result.h"

namespace sb::analysis {

inline constexpr int kScurvePoints = 51;  // x0 = 0.02 i, i = 0..50
inline constexpr double kScurveStepPx = 0.02;

struct ScurveOptions {
  double sigmaPx = 0.5;
  SensitiveArea side = SensitiveArea::Right;  // the paper's Table 1 sensor
  double fillFactor = 0.8;
  int windowSize = 0;               // odd side in pixels; 0 = automatic "no truncation"
  std::optional<double> energy;     // total grey (full pixels); required by the effects below
  std::optional<double> threshold;  // grey; pixels >= threshold take part
  ThresholdConvention convention = ThresholdConvention::Raw;
  double backgroundGrey = 0.0;
  double noiseStdGrey = 0.0;
  std::uint64_t seed = 1;
  std::optional<double> fullWellGrey;
  bool quantise = false;
  double y0Px = 0.0;

  // InvalidArgument naming the option, e.g. "--sigma must be > 0, got -1".
  Status validate() const;
};

struct ModelScurvePoint {
  double x0Px = 0.0;
  double analyticPx = 0.0;    // eq. 13: A sin(2 pi x0 + phi) + B
  double integratedPx = 0.0;  // x_hat - x0 from pixel integration + centre of gravity; 0 if unusable
  bool usable = true;
  CentroidStatus status = CentroidStatus::Ok;
};

struct ScurveResult {
  SineModel model;                       // as the paper writes it (A < 0 for these spots)
  SineModel normalised;                  // A >= 0, phase in (-pi, pi]
  std::vector<ModelScurvePoint> points;  // kScurvePoints
  double maxAbsDifferencePx = 0.0;       // over the usable points
  int windowSize = 0;                    // the side actually used
  int unusablePoints = 0;
  std::vector<std::string> notes;  // one line per unusable point, and other remarks
};

Result<ScurveResult> simulateScurve(const ScurveOptions& options);

// One harmonic of a curve sampled at N uniformly spaced points over one period (x = i / N):
// curve ~= mean + amplitude sin(2 pi k x + phase), by the discrete Fourier sum. amplitude >= 0.
struct Harmonic {
  double amplitudePx = 0.0;
  double phaseRad = 0.0;
};
// Needs N >= 2k + 1 finite samples. For an S-curve pass the points i = 0..49 (the 51st repeats
// the first one period later).
Result<Harmonic> harmonic(std::span<const double> curve, int k = 1);
// The integrated curve's first 50 values (i = 0..49), the input harmonic() expects.
std::vector<double> integratedPeriod(const ScurveResult& result);

}  // namespace sb::analysis
