#pragma once
// Calibration of the star sensor on the two-axis bench (the paper's section 5): a Levenberg-Marquardt
// fit of the bench geometry of optics.h (focal length, principal point, radial distortion k1 and
// optionally k2, the mounting rotation, the collimator direction) to a grid of positions: commanded
// outer / inner angles and the mean centroid measured at each.
//
// The forward model IS BenchGeometry::imagePoint (the one the simulated sensor renders with), so a
// grid synthesised from chosen parameters is fitted back exactly.
//
// Degeneracy. To first order in the field angle, a mounting tilt (mountX, mountY), a shift of the
// principal point and a collimator misalignment all move every star image by the same constant
// (f * tilt is a shift). They separate only through second-order terms: the plate scale's
// f tan^2(theta) growth under a tilt, and the frames' rotations not commuting (an outer offset seen
// after an inner rotation is not a fixed mounting rotation). On the paper's 16 deg grid these terms
// are large enough to fit every parameter at once: the column-normalised Jacobian's condition number
// is about 700 and no correlation exceeds 0.96 (docs/analysis-model.md), so the default, Full,
// fits the whole physical model (k2 on request) and a grid synthesised from any chosen optics keys
// comes back exactly. Folding instead (holding the tilts and the collimator, letting the principal
// point carry them) is well conditioned (condition ~5) but leaves a systematic residual of order
// f * tilt * tan^2(theta) (0.02 px for 0.05 deg tilts on the paper's grid) in the residuals (f, k1
// and the roll stay close); it is offered for small grids, where the second-order terms vanish. A set whose
// Jacobian is numerically rank deficient on the grid given (a single scan line, a tiny grid) comes back not
// usable, with the weakest parameter combination named: never a singular solve.
//
// Failure policy (as sine_fit.h): malformed input is refused with an error (non-finite angles, a
// present position with a non-finite centroid, negative std, bad options); a fit that cannot be
// trusted comes back with usable = false and the reason (missing positions when they are not
// allowed, too few positions, a degenerate parameter set, no convergence). Nothing is ever NaN.

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/optics.h"
#include "analysis/result.h"

namespace sb::analysis {

// One grid position: the commanded angles and the centroid statistics over its samples.
struct GridRecord {
  double outerDeg = 0.0;
  double innerDeg = 0.0;
  double xPx = 0.0;  // mean centroid
  double yPx = 0.0;
  double stdXPx = 0.0;  // sample std of the position's centroids (0: unknown)
  double stdYPx = 0.0;
  std::size_t count = 1;  // centroids averaged; 0 = the position produced none (missing)
};

enum class CalibParam {
  FocalLength,
  PrincipalX,
  PrincipalY,
  K1,
  K2,
  MountX,  // tilt about the sensor's x axis
  MountY,  // tilt about the sensor's y axis
  MountZ,  // roll about the boresight
  CollimatorAzimuth,
  CollimatorElevation,
};
inline constexpr std::size_t kCalibParamCount = 10;
// The bench file's key of the parameter (focal_length_px, principal_x_px, k1, mount_z_deg ...).
std::string_view calibParamName(CalibParam p);
double calibParamValue(const BenchGeometryParams& g, CalibParam p);
void setCalibParam(BenchGeometryParams& g, CalibParam p, double value);

enum class Parametrisation {
  Full,                   // default: f, cx, cy, k1, [k2], mountX, mountY, roll, collimator az, el
  PrincipalPointAndRoll,  // f, cx, cy, k1, [k2], roll; tilts and collimator held (folded into cx, cy)
  TiltsAndRoll,           // f, k1, [k2], mountX, mountY, roll; principal point and collimator held
  Custom,                 // CalibrationOptions::freeMask
};

struct CalibrationOptions {
  // Start values, and the values of every held parameter; signs and detector size are taken as is.
  BenchGeometryParams nominal = BenchGeometryParams::paperDefaults();
  Parametrisation parametrisation = Parametrisation::Full;
  bool fitK2 = false;                             // adds k2 to the named parametrisations
  std::array<bool, kCalibParamCount> freeMask{};  // Custom: true = fitted
  // Weights count / std^2 per axis (every present position's std must then be > 0).
  bool weighted = false;
  // false: a grid with a missing position (count 0) is not usable; true: fit the rest.
  bool allowMissingPositions = false;
  // At least this many present positions, and at least one residual more than parameters.
  std::size_t minPositions = 9;
  int maxFunctionEvaluations = 2000;
  // A free parameter combination whose singular value (column-normalised Jacobian) falls below
  // this fraction of the largest is called degenerate: its standard error would be more than
  // 1 / threshold times the best-determined one's. The Full set on the paper's grid: 1.4e-3.
  double degeneracyThreshold = 1e-6;

  Status validate() const;
  // The fitted parameters, in CalibParam order.
  std::vector<CalibParam> freeParams() const;
};

struct CalibrationResidual {
  double dxPx = 0.0;  // measured - model
  double dyPx = 0.0;
  bool present = true;  // false for a missing position (residual 0, not fitted)
};

struct CalibrationResult {
  bool usable = false;
  std::string reason;              // why not usable; empty when usable
  BenchGeometryParams params;      // fitted values; held ones at nominal
  std::vector<CalibParam> fitted;  // in CalibParam order
  std::vector<CalibParam> held;
  std::array<double, kCalibParamCount> standardErrors{};  // 0 for held parameters
  Eigen::MatrixXd correlation;                            // over `fitted`, in its order
  std::vector<CalibrationResidual> residuals;             // one per input record, in input order
  double rmsResidualPx = 0.0;                             // over both axes of the present positions
  double rmsResidualXPx = 0.0;
  double rmsResidualYPx = 0.0;
  double residualVariance = 0.0;  // chi2 / dof (weighted: relative weights' scale)
  int degreesOfFreedom = 0;
  int iterations = 0;
  int functionEvaluations = 0;
  std::size_t positionsUsed = 0;
  std::size_t positionsMissing = 0;
  double conditionNumber = 0.0;  // of the column-normalised Jacobian at the solution

  double value(CalibParam p) const { return calibParamValue(params, p); }
  double standardError(CalibParam p) const { return standardErrors[static_cast<std::size_t>(p)]; }
  // Correlation of two fitted parameters; nullopt when either was held.
  std::optional<double> correlationOf(CalibParam a, CalibParam b) const;
};

Result<CalibrationResult> calibrate(std::span<const GridRecord> records,
                                    const CalibrationOptions& options = {});

// A square grid of turntable positions, outer and inner each from -halfSpanDeg to +halfSpanDeg in
// stepDeg (the paper: 8 and 2, 81 positions), outer varying fastest.
Result<std::vector<TurntableAngles>> squareGrid(double halfSpanDeg, double stepDeg);
// Noise-free grid records where `geometry` images each position (known-answer data).
Result<std::vector<GridRecord>> gridRecordsFromGeometry(const BenchGeometry& geometry,
                                                        std::span<const TurntableAngles> positions);

}  // namespace sb::analysis
