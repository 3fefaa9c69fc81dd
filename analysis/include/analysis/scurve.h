#pragma once
// S-curve extraction from a turntable scan, and its sine / harmonic fit.
//
// A scan steps one turntable axis (outer -> image x, inner -> image y) with the other fixed; at
// each position the sensor's centroids along the scanned image axis are reduced to mean, std and
// count. The S-curve error is measured - true, where the true image position is estimated either
//   Optics:    from the bench geometry at the commanded angles (so the local plate scale at the
//              position's field angle is used, not the centre's), plus a constant offset (the
//              collimator / principal-point misalignment), estimated as the mean difference unless
//              it is known; or
//   LinearFit: from a least-squares line measured = p0 + p1 * commandedDeg; or
//   LinearJointFit: the line and the periodic error fitted together (alternating until the true
//              positions move by < 1e-10 px), which removes the plain line's bias: over a span of
//              N px the plain line takes a slope of order 6 A / (pi N^2) from the S-curve itself.
// Either way an estimated offset also absorbs the S-curve's own constant B, so the fitted phase is
// referred to the estimated true position: phi_fit = phi - 2 pi B (ScurveFit::note says so).

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/optics.h"
#include "analysis/result.h"
#include "analysis/sine_fit.h"

namespace sb::analysis {

enum class ScanAxis { Outer, Inner };  // Outer: the image x coordinate moves; Inner: y
enum class TruthMethod { Optics, LinearFit, LinearJointFit };
// The names the command line (`--method`), the stored options and model files use: optics, linear, joint.
std::string_view truthMethodName(TruthMethod method);
std::optional<TruthMethod> parseTruthMethod(std::string_view name);

struct ScanPosition {
  double commandedDeg = 0.0;  // the scanned axis
  double otherDeg = 0.0;      // the fixed axis
  double meanPx = 0.0;        // mean centroid along the scanned image axis
  double stdPx = 0.0;         // sample std of the position's centroids
  std::size_t count = 0;      // number of centroids averaged
};

struct ScurvePoint {
  double commandedDeg = 0.0;
  double truePx = 0.0;  // estimated true image position
  double measuredPx = 0.0;
  double errorPx = 0.0;  // measured - true
  double stdPx = 0.0;
  std::size_t count = 0;
};

struct ScurveExtraction {
  TruthMethod method = TruthMethod::Optics;
  ScanAxis axis = ScanAxis::Outer;
  double scalePxPerDeg = 0.0;  // LinearFit: p1; Optics: (true_last - true_first) / (cmd_last - cmd_first)
  double offsetPx = 0.0;       // LinearFit: p0; Optics: the constant added to the optics' image point
  bool offsetEstimated = true;
  std::vector<ScurvePoint> points;
  double errorMeanPx = 0.0;
  double errorStdPx = 0.0;  // sample std of errorPx: the paper's "std before compensation"
  double errorPeakToPeakPx = 0.0;
  double spanPx = 0.0;  // |true_last - true_first|
  bool usable = true;
  std::string reason;  // why not usable (a span below one pixel)
};

// Refuses: fewer than two positions, non-finite values, count 0, negative std, commanded angles
// that are not strictly monotonic, angles the geometry cannot image.
Result<ScurveExtraction> extractScurveOptics(std::span<const ScanPosition> scan, ScanAxis axis,
                                             const BenchGeometry& geometry,
                                             std::optional<double> knownOffsetPx = std::nullopt);
Result<ScurveExtraction> extractScurveLinear(std::span<const ScanPosition> scan, ScanAxis axis);
// harmonics: the periodic model fitted with the line (K >= 1; 1 is the sine). Fails with NotUsable
// when the alternation does not settle in 100 rounds.
Result<ScurveExtraction> extractScurveLinearJoint(std::span<const ScanPosition> scan, ScanAxis axis,
                                                  int harmonics = 1);

struct ScurveFitOptions {
  int harmonics = 0;      // 0: the sine fit only; K >= 1: also a K-harmonic fit
  bool weighted = false;  // weights count / std^2 (every std must then be > 0)
};

struct ScurveFit {
  TruthMethod method = TruthMethod::Optics;
  SineFit sine;  // error against frac(truePx)
  std::optional<HarmonicFit> harmonic;
  std::string note;  // what the phase is referred to
  bool usable = true;
  std::string reason;

  // The model to compensate with: the harmonic fit when there is one, else the sine.
  HarmonicModel model() const;
};

Result<ScurveFit> fitScurve(const ScurveExtraction& extraction, const ScurveFitOptions& options = {});

}  // namespace sb::analysis
