#pragma once
// The simulated star sensor's parameters and presets: plain data with their validation, no physics.
// The bench file describes them (acquisition/bench_config.h) and the simulated sensor renders with
// them (devices/sim/sensor_model.h); they live in devices proper so that acquisition needs no
// simulator code (docs/architecture.md, "Targets and what they link"). The namespace stays
// devices::sim: they describe the simulated sensor, and every user already names them so.

#include <chrono>
#include <cstdint>
#include <optional>
#include <string_view>

#include "analysis/optics.h"
#include "analysis/pixel_model.h"
#include "analysis/result.h"

namespace sb::devices::sim {

struct SensorPixelParams {
  // Calibrated (the paper's Table 1 has 0.50 px, right-side rectangle): see docs/simulated-sensor.md.
  double sigmaPx = 0.333;
  analysis::SensitiveArea area = analysis::SensitiveArea::Left;
  double fillFactor = 0.80;
  double lShapeAspect = 1.0;  // LShape only: the missing corner's width / height (1: symmetric)
  // The area mirrored about the pixel's horizontal centre line (y -> -y): an L-shape's cut corner
  // then sits at the high-x, low-y corner, so the y profile of the area is skewed the other way
  // from the x profile and the x and y S-curves take distinct phases (+2.8 against -2.8 rad).
  bool mirrorY = false;
  friend bool operator==(const SensorPixelParams&, const SensorPixelParams&) = default;
};

// The pixel response map: how each pixel departs from the nominal one. Every value is drawn per
// pixel from a hash of (seed, column, row), so the map costs no memory and no start-up time and a
// pixel answers the same whenever it is rendered. Scatters are rms values of a bell-shaped
// (Irwin-Hall) distribution. All zero: every pixel the nominal one (the `ideal` preset).
struct SensorPixelMapParams {
  double centreScatterPx = 0.0;  // the sensitive area's offset from its nominal place, each axis
  // A shared-readout (2 x 2) layout mirrors neighbouring photodiodes: the sensitive area of even
  // columns sits +offset from nominal, of odd columns -offset (rows likewise). Deterministic, with a
  // period of two pixels, so the one-pixel S-curve model cannot take it out.
  double sharedOffsetXPx = 0.0;
  double sharedOffsetYPx = 0.0;
  double fillFactorScatter = 0.0;  // relative scatter of the sensitive area's linear size
  double prnu = 0.0;               // photo-response non-uniformity: relative gain scatter
  double dsnuGrey = 0.0;           // dark-signal non-uniformity: per-pixel dark offset (grey)
  double hotPixelFraction = 0.0;   // fraction of pixels with a raised dark level ...
  double hotPixelGrey = 0.0;       // ... of this many grey (below the threshold; brighter ones the
                                   // on-board defect table masks)
  std::uint64_t mapSeed = 0;       // 0: derived from the sensor's seed (a different chip per seed)

  bool geometric() const {
    return centreScatterPx > 0.0 || fillFactorScatter > 0.0 || sharedOffsetXPx != 0.0 ||
           sharedOffsetYPx != 0.0;
  }
  bool any() const {
    return geometric() || prnu > 0.0 || dsnuGrey > 0.0 || (hotPixelFraction > 0.0 && hotPixelGrey != 0.0);
  }
  friend bool operator==(const SensorPixelMapParams&, const SensorPixelMapParams&) = default;
};

// Optics that change across the field, as functions of the field angle theta relative to the half
// field of view theta_e (10 deg): closed form, so rendering stays a sum of Gaussians.
//   relative illumination  cos^n(theta) (1 - vignettingAtEdge (theta / theta_e)^2)
//   core sigma             sigmaPx (1 + sigmaGrowthAtEdge (theta / theta_e)^2)
//   coma component         a second Gaussian of sigma comaSigmaPx carrying comaWeightAtEdge
//                          (theta / theta_e) of the light, offset radially outwards by
//                          comaShiftAtEdgePx (theta / theta_e): the flare of third-order coma
//                          (linear in the field height). The light-weighted centre moves outwards
//                          too, as a real star image's does (a distortion-like offset).
//   astigmatism            an elliptical core: the variance along x is sigma^2 (1 - a0 + d cos 2 phi)
//                          and along y sigma^2 (1 + a0 - d cos 2 phi), with a0 = astigmatismOnAxis
//                          (a decentred or tilted element: the same everywhere) and
//                          d = astigmatismAtEdge (theta / theta_e)^2 (third-order astigmatism: the
//                          radial/tangential spot longer than the sagittal one by d), phi the field
//                          point's azimuth. The covariance term d sin 2 phi is dropped so that the
//                          spot stays separable (exact on the detector's x and y axes, where the
//                          paper's scans run). Each variance is kept >= 0.25 sigma^2.
//   focal-plane tilt       both core variances x (1 + focalPlaneTiltAtEdge u), u = (x - x0) / (f tan
//                          theta_e), the image's x offset over the half detector: the detector
//                          tilted about its y axis against the focal plane. With the centre focused
//                          off best (the focus balanced over the field), the defocus grows on one
//                          side and shrinks on the other, so the blur variance changes linearly in
//                          x to first order. Kept >= 0.25 too.
// All zero: the same PSF everywhere (the `ideal` preset).
struct SensorFieldOpticsParams {
  double illuminationCosPower = 0.0;
  double vignettingAtEdge = 0.0;
  double sigmaGrowthAtEdge = 0.0;
  double comaWeightAtEdge = 0.0;
  double comaShiftAtEdgePx = 0.0;
  double comaSigmaPx = 0.6;
  double astigmatismOnAxis = 0.0;     // -0.4 .. 0.4
  double astigmatismAtEdge = 0.0;     // -0.4 .. 0.4
  double focalPlaneTiltAtEdge = 0.0;  // -0.5 .. 0.5: the core variance's change at the +x edge

  bool any() const {
    return illuminationCosPower != 0.0 || vignettingAtEdge != 0.0 || sigmaGrowthAtEdge != 0.0 ||
           comaWeightAtEdge != 0.0 || astigmatismOnAxis != 0.0 || astigmatismAtEdge != 0.0 ||
           focalPlaneTiltAtEdge != 0.0;
  }
  friend bool operator==(const SensorFieldOpticsParams&, const SensorFieldOpticsParams&) = default;
};

enum class SensorPreset { Ideal, Lab };
std::string_view toString(SensorPreset preset) noexcept;
// "ideal" or "lab".
Result<SensorPreset> parseSensorPreset(std::string_view text);

// Magnitude and band -> photo-electrons. The zero point is Vega's spectrum (an A0V star of V = 0,
// Bessell, Castelli & Plez 1998 V/R/I absolute fluxes, as photons), scaled by 10^(-0.4 m) and cut
// to the star simulator's band; the quantum efficiency falls linearly from qeAtLoNm at loNm to
// qeAtHiNm at hiNm and is zero outside [loNm, hiNm] (the sensor's band filter).
struct SensorPhotometryParams {
  int sensorBandLoNm = 560;
  int sensorBandHiNm = 820;
  double qeAtLo = 0.50;
  double qeAtHi = 0.30;
  double zeroPointScale = 1.0;  // multiplies the Vega zero point (a source spectrum other than A0V)
  // Table 1's "gain 2.47" is the readout's analogue (programmable) gain, dimensionless ("2.47 倍"):
  // electronsPerDn = fullWellE / 2^adcBits / analogGain = 79.07 e-/DN.
  double analogGain = 2.47;
  double fullWellE = 50000.0;
  int adcBits = 8;  // grey levels 0 .. 255

  double electronsPerDn() const;
  int adcMaxDn() const;  // 2^adcBits - 1
};

struct SensorNoiseParams {
  bool shotNoise = true;             // Poisson photo-electrons
  double backgroundMeanGrey = 0.02;  // lab-measured dark/background level (before rounding)
  double backgroundStdGrey = 0.20;   // lab-measured: read noise (0.20 DN = 16 e-) + dark noise
  double readNoiseE = 0.0;           // extra read noise, added in quadrature to the above
};

// Where the on-board result's x and y come from. Rendered: the centre of gravity of the rendered
// pixels (the sensor as built, S-curve and all). Truth: a known-answer test mode, not a sensor: the
// spot is still rendered and found (grey sum, peak, flags as usual), but its x and y are the true
// image position (BenchGeometry::imagePoint, the optics the renderer uses, light-weighted over the
// exposure) plus seeded Normal(0, truthNoisePx) per axis, so centroids carry no S-curve and a
// calibration can be checked against the optics keys exactly.
enum class CentroidMode { Rendered, Truth };
std::string_view toString(CentroidMode mode) noexcept;
// "rendered" or "truth".
Result<CentroidMode> parseCentroidMode(std::string_view text);

struct OnBoardParams {
  double thresholdGrey = 2.0;    // a pixel takes part when grey >= threshold
  int centroidWindowPx = 5;      // odd, centred on the spot's brightest pixel
  double blendDistancePx = 3.0;  // local maxima closer than this are one spot, flagged blended
  int renderMarginPx = 5;        // rendered window: the spot's track plus this margin on each side
  int subInstants = 5;           // truth samples over an exposure (a moving star smears)
  // The brightest star the sensor is designed to centroid whole (Table 1: 4.0 Mv, the sensor's
  // band): a sensor whose centroid window would cut it (a pixel at the threshold on the window's
  // border, on axis) is refused. Empty: not checked.
  std::optional<double> designMagnitude = 4.0;
  CentroidMode centroidMode = CentroidMode::Rendered;
  double truthNoisePx = 0.0;  // Truth mode only: the std of the noise added per axis, 0 .. 1 px
};

struct SensorTimingParams {
  double frameRateHz = 5.0;                    // 1 .. 50
  std::chrono::microseconds exposure{140000};  // <= the frame period
  double clockDriftPpm = 20.0;                 // sensor clock rate relative to the host's, |.| <= 100
  // Sensor time at host time 0 (how long the sensor had been powered when the host clock started).
  std::chrono::nanoseconds powerUpOffset{std::chrono::seconds{37}};
  std::chrono::nanoseconds outputLatency{std::chrono::milliseconds{2}};    // end of exposure -> frame
  std::chrono::nanoseconds outputJitterMax{std::chrono::milliseconds{1}};  // uniform [0, max)

  std::chrono::nanoseconds periodNs() const;  // 1 / frameRateHz on the sensor clock
};

struct SensorSimParams {
  analysis::SensorOptics optics;
  analysis::ImageAxisSigns axisSigns;  // the bench's, not the sensor's: from the turntable's axes
  SensorPixelParams pixel;
  SensorPixelMapParams map;
  SensorFieldOpticsParams field;
  SensorPhotometryParams photometry;
  SensorNoiseParams noise;
  OnBoardParams onBoard;
  SensorTimingParams timing;
  std::uint64_t seed = 20130421;

  // The `ideal` preset (the default member values): one pixel shape everywhere, the same PSF over
  // the field, no mounting roll; its S-curve is an almost pure sine.
  static SensorSimParams calibrated() { return SensorSimParams{}; }
  static SensorSimParams ideal() { return SensorSimParams{}; }
  // The `lab` preset: the paper's laboratory as closely as physics allows (pixel response map,
  // L-shaped sensitive area, coma and vignetting towards the field edge, a mounting roll).
  // docs/simulated-sensor.md gives every value and its source.
  static SensorSimParams lab();
  static SensorSimParams preset(SensorPreset which);
  // The paper's Table 1 as printed (sigma 0.50 px, rectangle on the pixel's right side, FF 0.80),
  // otherwise the calibrated values: its S-curve is far smaller than the lab's (~0.007 px).
  static SensorSimParams paperTable1();

  // One message naming the first wrong field.
  Status validate() const;
};

}  // namespace sb::devices::sim
