#pragma once
// The simulated star sensor's physics: bench truth -> photo-electrons -> a rendered window of grey
// levels -> the sensor's on-board centroiding (../shared/protocols/star-sensor-link.md, "Sensor
// characteristics"). Pure: no I/O, no clock, randomness only from the Random the caller passes.
//
// Every centroid comes from rendered pixels, never from a model curve: the spot is integrated over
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
#include <span>
#include <vector>

#include "analysis/optics.h"
#include "analysis/pixel_model.h"
#include "analysis/random.h"
#include "analysis/result.h"
#include "devices/sensor_frames.h"
#include "devices/sim/bench_truth.h"

namespace sb::devices::sim {

struct SensorOpticsParams {
  double fieldOfViewDeg = 20.0;  // full field, square detector
  int detectorPx = 1024;         // 1024 x 1024
  double pixelPitchUm = 15.0;
  double principalXPx = 511.5;
  double principalYPx = 511.5;
  int signX = +1;  // see analysis/optics.h
  int signY = +1;
  double mountXDeg = 0.0;  // mounting rotation inner frame -> sensor (small angles)
  double mountYDeg = 0.0;
  double mountZDeg = 0.0;
  double distortionK1 = 0.0;  // radial distortion on normalised coordinates
  double distortionK2 = 0.0;
  double collimatorAzimuthDeg = 0.0;  // collimator alignment, as turntable angles
  double collimatorElevationDeg = 0.0;
  double apertureMm = 40.0;  // clear, unobstructed entrance pupil diameter
  double transmission = 0.94;
};

struct SensorPixelParams {
  // Calibrated (the paper's Table 1 has 0.50 px, right-side rectangle): see docs/simulated-sensor.md.
  double sigmaPx = 0.333;
  analysis::SensitiveArea area = analysis::SensitiveArea::Left;
  double fillFactor = 0.80;
};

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

struct OnBoardParams {
  double thresholdGrey = 2.0;    // a pixel takes part when grey >= threshold
  int centroidWindowPx = 5;      // odd, centred on the spot's brightest pixel
  double blendDistancePx = 3.0;  // local maxima closer than this are one spot, flagged blended
  int renderMarginPx = 5;        // rendered window: the spot's track plus this margin on each side
  int subInstants = 5;           // truth samples over an exposure (a moving star smears)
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
  SensorOpticsParams optics;
  SensorPixelParams pixel;
  SensorPhotometryParams photometry;
  SensorNoiseParams noise;
  OnBoardParams onBoard;
  SensorTimingParams timing;
  std::uint64_t seed = 20130421;

  // The calibrated defaults (the default member values).
  static SensorSimParams calibrated() { return SensorSimParams{}; }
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
};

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

  // Renders one exposure: `samples` are the truth at equally spaced instants over the exposure
  // (each carries 1/n of the light). Refused for no samples, non-finite angles or magnitudes.
  Status renderExposure(std::span<const ExposureSample> samples, std::chrono::microseconds exposure,
                        analysis::Random& random, RenderedExposure& out,
                        std::span<const ExtraSpot> extra = {}) const;

  // The sensor's on-board rule on the rendered grey levels (see the ICD).
  void centroidOnBoard(const RenderedExposure& exposure, OnBoardResult& out) const;

 private:
  SensorModel(const SensorSimParams& params, analysis::BenchGeometry geometry,
              analysis::PixelResponse response);

  SensorSimParams params_;
  analysis::BenchGeometry geometry_;
  analysis::PixelResponse response_;
  double electronsPerDn_ = 1.0;
  int adcMaxDn_ = 255;
  double noiseStdGrey_ = 0.0;
  // Running integral of QE x Vega photon density, one entry per nm from sensorBandLoNm, so that a
  // band's photon rate is a difference of two entries (photons s^-1 m^-2 at magnitude 0).
  std::vector<double> cumulativeRate_;
};

// Q16.16 as on the wire: round to the nearest 1/65536, ties away from zero.
double toQ16Grid(double valuePx);

}  // namespace sb::devices::sim
