#pragma once
// The simulated star sensor's physics: bench truth -> photo-electrons -> a rendered window of grey
// levels -> the sensor's on-board centroiding (../shared/protocols/star-sensor-link.md, "Sensor
// characteristics"). Pure: no I/O, no clock, randomness only from the Random the caller passes.
//
// Every centroid comes from rendered pixels, never from a model curve (the known-answer test mode,
// CentroidMode::Truth, aside: it reports the true position instead): the spot is integrated over
// each pixel's sensitive area (analysis/pixel_model.h), shot noise, background and read noise,
// ADC clipping and quantisation are applied, and the on-board rule runs on the resulting integer
// grey levels. Only a window around the predicted spot is rendered; the rest of the detector holds
// background only, and its noise (0.20 grey std) cannot reach the 2-grey threshold (a 7-sigma event
// per pixel once the 0.5-grey rounding step is counted).
//
// The defaults are calibrated so that the simulated sensor reproduces both of the paper's measured
// figures (S-curve std 0.048 px at the field centre, random error 0.0036 px); docs/simulated-sensor.md
// gives the photometric chain, the values chosen and why, and the figures measured with this code.

#include <chrono>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>
#include <vector>

#include "analysis/optics.h"
#include "analysis/pixel_model.h"
#include "analysis/random.h"
#include "analysis/result.h"
#include "devices/sensor_frames.h"
#include "devices/sim/bench_truth.h"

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

// The truth at one instant of an exposure.
struct ExposureSample {
  FrameAngles angles;
  StarLight light;
};

// A star the sensor sees besides the simulator's (a ghost, a stray reflection): offset from the
// true star on the detector, with its own magnitude.
struct ExtraSpot {
  double dxPx = 0.0;
  double dyPx = 0.0;
  double magnitude = 5.0;
};

inline constexpr int kMaxExtraSpotOffsetPx = 24;
inline constexpr int kMaxRenderSidePx = 64;

// The rendered part of the detector for one exposure. Reused between exposures (no allocation once
// its buffers have grown).
struct RenderedExposure {
  analysis::PixelWindow window{0, 0, 0, 0};  // empty when the star is off the detector or unlit
  std::vector<std::uint16_t> grey;           // row by row
  double trueXPx = 0.0;                      // the light-weighted mean true spot centre over the exposure
  double trueYPx = 0.0;
  double signalElectrons = 0.0;  // expected photo-electrons of the star (full pixels, before FF)
  bool starOnDetector = false;
  // Working buffers (mean grey before the detector effects, one sub-instant's spot); kept here so
  // that rendering allocates nothing once they have grown.
  std::vector<double> meanGrey;
  std::vector<double> spotGrey;
  // The last exposure's noise-free image and what it was rendered from: a still star (the bench's
  // usual case: 20 exposures a position) is rendered once, only its noise drawn again.
  std::vector<double> cleanGrey;
  std::vector<double> cacheKey;
  // The pixel response map over the window (computed when the window moves).
  analysis::PixelWindow mapWindow{0, 0, 0, 0};
  std::vector<analysis::PixelPerturbation> mapShape;
  std::vector<double> mapGain;
  std::vector<double> mapDarkGrey;
};

// One pixel of the response map (pure: a function of the seed and the pixel).
struct PixelMapEntry {
  analysis::PixelPerturbation shape;
  double gain = 1.0;
  double darkGrey = 0.0;  // DSNU offset plus a hot pixel's raised level
  bool hot = false;
};
PixelMapEntry pixelMapEntry(const SensorPixelMapParams& map, std::uint64_t seed, int col, int row) noexcept;

struct OnBoardSpot {
  StarRecord record;  // x/y already on the wire's Q16.16 grid
  int peakCol = 0;    // the brightest pixel
  int peakRow = 0;
};

struct OnBoardResult {
  std::vector<OnBoardSpot> spots;  // brightest first, at most kMaxStarsPerList
  bool truncated = false;          // more spots than a star list carries
};

// A validated sensor: optics, photometry, detector and on-board centroiding.
class SensorModel {
 public:
  static Result<SensorModel> create(const SensorSimParams& params);

  const SensorSimParams& params() const { return params_; }
  const analysis::BenchGeometry& geometry() const { return geometry_; }
  double electronsPerDn() const { return electronsPerDn_; }
  int adcMaxDn() const { return adcMaxDn_; }

  // Expected photo-electrons of a star over one exposure on a detector of full pixels (the
  // fill-factor loss is in the pixel integration). 0 when unlit or when the bands do not overlap.
  double signalElectrons(const StarLight& light, std::chrono::microseconds exposure) const;
  double signalElectrons(double magnitude, int bandLoNm, int bandHiNm,
                         std::chrono::microseconds exposure) const;

  // Where the optics image the star for these true frame angles.
  Result<analysis::ImagePoint> truePosition(const FrameAngles& angles) const;

  // The point-spread function at a detector position: the core Gaussian and the coma component
  // (weight 0 on axis or without field optics), and the relative illumination there.
  struct LocalPsf {
    double coreSigmaPx = 0.0;   // along x
    double coreSigmaYPx = 0.0;  // along y (differs from x with astigmatism)
    double comaWeight = 0.0;
    double comaDxPx = 0.0;
    double comaDyPx = 0.0;
    double comaSigmaPx = 0.0;
    double illumination = 1.0;
  };
  LocalPsf localPsf(double xPx, double yPx) const;

  // The mean grey a star of this magnitude puts, at worst, on one pixel of the centroid window's
  // border (the star's centre anywhere in the brightest pixel, on axis): validation refuses a
  // sensor whose design star (Table 1: 4.0 Mv) would be flagged 'touches window edge' in every frame.
  double worstBorderGrey(double magnitude) const;

  // Renders one exposure: `samples` are the truth at equally spaced instants over the exposure
  // (each carries 1/n of the light). Refused for no samples, non-finite angles or magnitudes.
  Status renderExposure(std::span<const ExposureSample> samples, std::chrono::microseconds exposure,
                        analysis::Random& random, RenderedExposure& out,
                        std::span<const ExtraSpot> extra = {}) const;

  // The sensor's on-board rule on the rendered grey levels (see the ICD).
  void centroidOnBoard(const RenderedExposure& exposure, OnBoardResult& out) const;

  // CentroidMode::Truth: the spot nearest the exposure's true position (within the centroid
  // window's half side plus a pixel) takes that position plus Normal(0, truthNoisePx) per axis, on
  // the wire's Q16.16 grid; other spots (a spurious star) keep their rendered centroids. Draws from
  // `random` only when there is such a spot and the noise is > 0. Does nothing in Rendered mode.
  void applyCentroidMode(const RenderedExposure& exposure, analysis::Random& random,
                         OnBoardResult& out) const;

 private:
  SensorModel(const SensorSimParams& params, analysis::BenchGeometry geometry,
              analysis::PixelResponse response);

  struct Source {
    double xPx;
    double yPx;
    double energyGrey;
  };
  // The noise-free image of `sources` into out.cleanGrey (out.window set), reusing the last one
  // when nothing changed.
  Status renderClean(std::span<const Source> sources, std::size_t perInstant, RenderedExposure& out) const;

  SensorSimParams params_;
  analysis::BenchGeometry geometry_;
  analysis::PixelResponse response_;
  double electronsPerDn_ = 1.0;
  int adcMaxDn_ = 255;
  double noiseStdGrey_ = 0.0;
  // Running integral of QE x Vega photon density, one entry per nm from sensorBandLoNm, so that a
  // band's photon rate is a difference of two entries (photons s^-1 m^-2 at magnitude 0).
  std::vector<double> cumulativeRate_;
  std::uint64_t mapSeed_ = 0;
  double halfFieldRad_ = 0.0;
  double focalPx_ = 1.0;
};

// Q16.16 as on the wire: round to the nearest 1/65536, ties away from zero.
double toQ16Grid(double valuePx);

}  // namespace sb::devices::sim
