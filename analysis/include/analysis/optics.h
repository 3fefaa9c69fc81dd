#pragma once
// Pinhole optics and the bench geometry shared by the simulated sensor and the analysis.
//
// Frames. Sensor frame: z along the boresight (towards the collimator at zero angles), x and y the
// detector's column and row directions. The outer frame turns about the lab vertical (= sensor y),
// the inner frame, carried by the outer, about the outer frame's horizontal axis (= sensor x).
// The direction towards the star, seen from the inner frame:
//     u_inner  = Rx(inner)^T Ry(outer)^T u_collimator
//     u_sensor = M u_inner,  M = Rz(mountZ) Ry(mountY) Rx(mountX)   (small mounting angles)
// with the right-handed rotations Rx, Ry, Rz. Projection (a mirrored column readout, so that a
// positive outer rotation moves the star towards +x and a positive inner rotation towards +y):
//     xn = -signX ux/uz,  yn = signY uy/uz                (normalised, undistorted)
//     (xd, yd) = (xn, yn) (1 + k1 r^2 + k2 r^4),  r^2 = xn^2 + yn^2   (radial distortion)
//     x = cx + f xd,  y = cy + f yd                        (pixels; pixel centres at integers)
// At zero angles, no mounting error and an aligned collimator, the star images at (cx, cy).
// The collimator's alignment is given as the turntable angles at which its star would image at the
// principal point with no mounting error: u_collimator = Ry(azimuth) Rx(elevation) z.

#include <array>

#include "analysis/result.h"

namespace sb::analysis {

struct ImagePoint {
  double xPx = 0.0;
  double yPx = 0.0;
};

struct TurntableAngles {
  double outerDeg = 0.0;
  double innerDeg = 0.0;
};

// f = (pixelCount / 2) * pitch / tan(fov / 2). 20 deg, 1024 px, 15 um -> 43.56 mm.
Result<double> focalLengthMm(double fieldOfViewDeg, int pixelCount, double pixelPitchUm);
// The same focal length in pixel units: (pixelCount / 2) / tan(fov / 2). 20 deg, 1024 px -> 2903.7 px.
Result<double> focalLengthPx(double fieldOfViewDeg, int pixelCount);

// Radial image distance (undistorted) of a ray at fieldAngleDeg: f tan(theta).
double radiusPxAtFieldAngle(double fieldAngleDeg, double focalPx);
// Field angle of an undistorted radial distance: atan(r / f).
double fieldAngleDegAtRadius(double radiusPx, double focalPx);
// Local plate scale at a field angle, d r / d theta = f sec^2(theta), in px per degree.
double plateScalePxPerDeg(double fieldAngleDeg, double focalPx);
// Image displacement of an angular step taken at a field angle (in the radial plane):
// f (tan(theta + step) - tan(theta)). Exact, not the centre's scale times the step.
double stepPx(double fieldAngleDeg, double angleStepDeg, double focalPx);
// Inverse of stepPx: the angular step that moves the image by stepPx from fieldAngleDeg.
double stepDeg(double fieldAngleDeg, double imageStepPx, double focalPx);

// Radial distortion on normalised coordinates, about the principal point.
struct RadialDistortion {
  double k1 = 0.0;
  double k2 = 0.0;
  // (xn, yn) undistorted -> distorted.
  std::array<double, 2> distort(double xn, double yn) const;
  // Distorted -> undistorted (Newton on the radius); fails where the mapping is not monotonic or
  // does not converge.
  Result<std::array<double, 2>> undistort(double xd, double yd) const;
  friend bool operator==(const RadialDistortion&, const RadialDistortion&) = default;
};

// The star sensor's optics as an instrument is described: its lens and detector, how it sits on the
// turntable's inner frame, and how the collimator is aligned to the turntable's zero. One type for
// the bench file (`[sensor.sim.optics]`, also the geometry of a real bench), the simulated sensor
// and, through BenchGeometryParams::fromOptics, the analysis' geometry. The defaults are the ideal
// sensor (principal point at the detector's centre, no mounting roll); the `lab` preset differs
// (devices/sim/sensor_model.h). The image-axis signs are not here: they are a property of the
// turntable's axes (the bench file's `[turntable.outer] sign`), see ImageAxisSigns.
struct SensorOptics {
  double fieldOfViewDeg = 20.0;  // full field, square detector
  int detectorPx = 1024;         // detectorPx x detectorPx pixels
  double pixelPitchUm = 15.0;
  double principalXPx = 511.5;
  double principalYPx = 511.5;
  double mountXDeg = 0.0;  // mounting rotation inner frame -> sensor frame, small angles
  double mountYDeg = 0.0;
  double mountZDeg = 0.0;
  RadialDistortion distortion;        // on normalised coordinates
  double collimatorAzimuthDeg = 0.0;  // collimator alignment, as turntable angles
  double collimatorElevationDeg = 0.0;
  // Photometric: the lens' clear, unobstructed entrance pupil and its transmission (the simulated
  // sensor's signal; the geometry does not use them).
  double apertureMm = 40.0;
  double transmission = 0.94;
  friend bool operator==(const SensorOptics&, const SensorOptics&) = default;
};

// How the turntable's positive rotations map onto the image axes: +1, a positive outer rotation
// moves the star towards +x (inner: +y); -1 for a bench mounted mirrored.
struct ImageAxisSigns {
  int x = +1;
  int y = +1;
  friend bool operator==(const ImageAxisSigns&, const ImageAxisSigns&) = default;
};

struct BenchGeometryParams {
  double focalPx = 0.0;  // required (> 0); see focalLengthPx()
  double principalXPx = 511.5;
  double principalYPx = 511.5;
  int signX = +1;          // +1: positive outer rotation -> +x; -1 flips the image x axis
  int signY = +1;          // +1: positive inner rotation -> +y
  double mountXDeg = 0.0;  // mounting rotation inner frame -> sensor frame, small angles (|.| <= 5 deg)
  double mountYDeg = 0.0;
  double mountZDeg = 0.0;
  double collimatorAzimuthDeg = 0.0;  // collimator misalignment (|.| <= 5 deg)
  double collimatorElevationDeg = 0.0;
  RadialDistortion distortion;  // |k1|, |k2| <= 1
  int widthPx = 1024;           // detector size, used only to refuse points far off the detector
  int heightPx = 1024;

  // Table 1 of the paper: 20 deg field, 1024 x 1024 pixels.
  static BenchGeometryParams paperDefaults();
  // The geometry of a sensor with these optics on a bench with these axis signs: the focal length
  // from the field of view and the detector size (fails as focalLengthPx does), every other field
  // as given. Not validated: BenchGeometry::create does that.
  static Result<BenchGeometryParams> fromOptics(const SensorOptics& optics, ImageAxisSigns signs);
  friend bool operator==(const BenchGeometryParams&, const BenchGeometryParams&) = default;
};

// The bench's star-image model: a value type built only through create(), so every instance holds
// validated parameters.
class BenchGeometry {
 public:
  static Result<BenchGeometry> create(const BenchGeometryParams& params);

  const BenchGeometryParams& params() const { return params_; }
  double focalPx() const { return params_.focalPx; }

  // Where the star images for the turntable at (outerDeg, innerDeg). Fails when the star is more
  // than 60 deg off the boresight (outside any plausible field) or the angles are not finite.
  Result<ImagePoint> imagePoint(double outerDeg, double innerDeg) const;
  // Inverse of imagePoint: the turntable angles (the branch nearest zero) that image the star at
  // (xPx, yPx).
  Result<TurntableAngles> anglesForImagePoint(double xPx, double yPx) const;
  // Field angle (deg, from the boresight) of the ray imaged at a detector point, distortion removed.
  Result<double> fieldAngleDeg(double xPx, double yPx) const;

 private:
  explicit BenchGeometry(const BenchGeometryParams& params);
  BenchGeometryParams params_;
  std::array<double, 9> mount_{};       // row-major M
  std::array<double, 3> collimator_{};  // u_collimator
};

}  // namespace sb::analysis
