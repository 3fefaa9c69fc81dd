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
#include "devices/sensor_sim_params.h"
#include "devices/sim/bench_truth.h"

namespace sb::devices::sim {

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
// Its pixels' noise is drawn lazily (SensorModel::realise): a pixel's grey level is a pure function
// of the exposure's noise key, the pixel and its noise-free mean, so the pixels the sensor never
// looks at need not be drawn, and a pixel drawn late is the pixel drawn early.
struct RenderedExposure {
  analysis::PixelWindow window{0, 0, 0, 0};  // empty when the star is off the detector or unlit
  // Row by row. Only the realised pixels hold their grey level, the others 0: every pixel that
  // could reach the on-board threshold is realised by renderExposure() (see SensorModel).
  std::vector<std::uint16_t> grey;
  std::vector<std::uint8_t> realised;  // 1 where grey holds this exposure's level
  double trueXPx = 0.0;                // the light-weighted mean true spot centre over the exposure
  double trueYPx = 0.0;
  double signalElectrons = 0.0;  // expected photo-electrons of the star (full pixels, before FF)
  bool starOnDetector = false;
  std::uint64_t noiseKey = 0;  // this exposure's, drawn from the sensor's pixel stream
  // A working buffer (one sub-instant's spot); kept here so that rendering allocates nothing once
  // it has grown.
  std::vector<double> spotGrey;
  // The last exposure's noise-free image and what it was rendered from: a still star (the bench's
  // usual case: 20 exposures a position) is rendered once, only its noise drawn again. With a
  // geometric pixel map, where each pixel costs its own integral, only the pixels that may reach
  // the threshold are integrated at once, the others when first realised (cleanReady); `spots`
  // are the image's Gaussian components, `spotSupport` the box each one lights (see
  // analysis::perturbedSupport).
  std::vector<double> cleanGrey;
  std::vector<std::uint8_t> cleanReady;
  std::vector<double> cacheKey;
  std::vector<analysis::Spot> spots;
  std::vector<analysis::PixelWindow> spotSupport;
  std::vector<double> boundX;  // working buffers of the bound on each pixel's light
  std::vector<double> boundY;
  // The shot noise's constants of cleanGrey's pixels, prepared when a pixel is first realised
  // (shotReady), and the pixels at or above the threshold-reach floor (see SensorModel).
  std::vector<analysis::PoissonMean> shotNoise;
  std::vector<std::uint8_t> shotReady;
  std::vector<std::uint32_t> candidates;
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

  // The sensor's on-board rule on the rendered grey levels (see the ICD). It reads only pixels at
  // or above the threshold, all of which renderExposure() has drawn.
  void centroidOnBoard(const RenderedExposure& exposure, OnBoardResult& out) const;

  // Draws the pixels of `region` (detector coordinates, clipped to the exposure's window) not yet
  // realised in this exposure; realiseAll() the whole window (the image a full readout would give).
  void realise(RenderedExposure& exposure, const analysis::PixelWindow& region) const;
  void realiseAll(RenderedExposure& exposure) const;

  // The noise-free grey below which a pixel reaches the on-board threshold with a probability
  // under kThresholdReachProbability a frame: renderExposure() draws every pixel at or above it,
  // so a pixel left undrawn changes a star list with at most that probability (the on-board rule
  // reads no pixel below the threshold). -infinity when the noise is so high that every pixel
  // must be drawn.
  double thresholdReachFloorGrey() const { return thresholdReachFloorGrey_; }
  static constexpr double kThresholdReachProbability = 1e-12;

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

  // One pixel's grey level in this exposure (k its index in the window, (col, row) its place).
  void realisePixel(RenderedExposure& exposure, std::size_t k, int col, int row) const;
  // One pixel's noise-free grey from exposure.spots (geometric map), to the bit what a render of
  // every pixel gives.
  void integratePixel(RenderedExposure& exposure, std::size_t k, int col, int row) const;
  // With a geometric map: integrates the pixels whose light may reach the threshold-reach floor.
  void integrateCandidates(RenderedExposure& exposure) const;

  SensorSimParams params_;
  analysis::DetectorEffects effects_;
  double thresholdReachFloorGrey_ = 0.0;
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
