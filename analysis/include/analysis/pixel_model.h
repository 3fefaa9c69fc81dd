#pragma once
// Pixel-integrated Gaussian star spot: the physics of the simulated sensor and of the S-curve
// studies (paper eq. 3, 5, 8), computed by direct summation over pixels in the image domain.
//
// Coordinates: the centre of pixel (col c, row r) is (c, r); the pixel spans [c-0.5, c+0.5] x
// [r-0.5, r+0.5]. "Left"/"Right" are the pixel's low-x/high-x edges, "Bottom"/"Top" its
// low-y/high-y edges (y drawn upwards; on a display where rows grow downwards, Bottom is the edge
// nearer row 0).
//
// Sensitive areas (fill factor FF = sensitive area / pixel area, FF in (0, 1]):
//   Full           the whole pixel (FF must be 1).
//   Right          [c+0.5-FF, c+0.5] x full height (the paper's case); Left [c-0.5, c-0.5+FF].
//   Top            full width x [r+0.5-FF, r+0.5];   Bottom  full width x [r-0.5, r-0.5+FF].
//   CentredSquare  a square of side sqrt(FF) centred on the pixel centre.
//   LShape         the union of a bottom strip (full width, y in [r-0.5, r-0.5+w]) and a left strip
//                  (full height, x in [c-0.5, c-0.5+w]) of equal width w = 1 - sqrt(1 - FF), so
//                  that 2w - w^2 = FF. FF = 1 is the full pixel.
//
// The PSF is I(x, y) = E / (2 pi sx sy) exp(-(x-x0)^2 / (2 sx^2) - (y-y0)^2 / (2 sy^2)) (round:
// sx = sy = sigma; an astigmatic spot has sy != sx, its axes along the pixel grid); a pixel's mean
// grey is the integral of I over its sensitive area, exact through erf: the area is a union of at
// most two disjoint rectangles and the Gaussian is separable on each. E is the spot's total grey
// on a detector of full pixels, so a detector of fill factor FF collects about FF * E.
//
// Hot path (the simulated sensor renders every frame): renderSpot() allocates nothing; it evaluates
// erf differences once per column and once per row (in chunks of kChunk columns) and fills the
// window as their outer product.

#include <array>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "analysis/random.h"
#include "analysis/result.h"

namespace sb::analysis {

enum class SensitiveArea { Full, Left, Right, Top, Bottom, CentredSquare, LShape };

std::string_view toString(SensitiveArea area) noexcept;
// "full", "left", "right", "top", "bottom", "centred-square" (also "square", "centre"), "l-shape" (also "l").
Result<SensitiveArea> parseSensitiveArea(std::string_view text);

// A rectangle of the sensitive area, as offsets from the pixel centre (px).
struct PixelRect {
  double x0 = -0.5;
  double x1 = 0.5;
  double y0 = -0.5;
  double y1 = 0.5;
};

class PixelResponse {
 public:
  // FF in (0, 1]; Full requires FF = 1. Refused with InvalidArgument otherwise.
  static Result<PixelResponse> make(SensitiveArea area, double fillFactor);
  static PixelResponse full() noexcept { return PixelResponse(); }
  // An L-shaped sensitive area of fill factor FF whose missing corner (the pixel's high-x, high-y
  // corner, where a 3T APS pixel keeps its transistors) is `aspect` times as wide as it is tall:
  // cut = cutX x cutY with cutX cutY = 1 - FF, cutX / cutY = aspect, both <= 1. aspect 1 is the
  // symmetric `LShape` of make(). Refused for FF outside (0, 1), aspect <= 0 or a cut wider than
  // the pixel.
  static Result<PixelResponse> lShape(double fillFactor, double aspect);

  // The same area with every rectangle moved by (dx, dy) and its sides scaled by (1 + scale) about
  // its own centre: the reference renderSpotPerturbed() is tested against. Not validated.
  PixelResponse perturbed(double dx, double dy, double scale) const noexcept;
  // The same area mirrored about the pixel's horizontal centre line (y -> -y): an L-shape's cut
  // corner moves from the high-y to the low-y side.
  PixelResponse mirroredY() const noexcept;

  SensitiveArea area() const noexcept { return area_; }
  double fillFactor() const noexcept { return fillFactor_; }
  // The disjoint rectangles whose union is the sensitive area: the first rectCount() entries.
  const std::array<PixelRect, 2>& rects() const noexcept { return rects_; }
  int rectCount() const noexcept { return rectCount_; }

 private:
  PixelResponse() = default;
  SensitiveArea area_ = SensitiveArea::Full;
  double fillFactor_ = 1.0;
  std::array<PixelRect, 2> rects_{};
  int rectCount_ = 1;
};

struct Spot {
  double x0Px = 0.0;
  double y0Px = 0.0;
  double sigmaPx = 0.5;
  double energy = 1.0;  // total grey on a detector of full pixels, before fill-factor loss
  // An astigmatic (elliptical, axis-aligned) spot: its sigma along y; 0 keeps it round (sigmaPx).
  double sigmaYPx = 0.0;

  double sigmaY() const noexcept { return sigmaYPx > 0.0 ? sigmaYPx : sigmaPx; }
};

// Refuses a spot the renderers cannot integrate: a non-finite position, sigma <= 0 (or a negative
// sigma along y), a negative or non-finite energy.
Status validateSpot(const Spot& spot);

// A rectangle of pixels: columns col0 .. col0+width-1, rows row0 .. row0+height-1, stored row by row.
struct PixelWindow {
  int col0 = 0;
  int row0 = 0;
  int width = 1;
  int height = 1;

  // An odd side x side window centred on pixel (col, row).
  static PixelWindow centred(int col, int row, int side) noexcept {
    return PixelWindow{col - side / 2, row - side / 2, side, side};
  }
  int pixelCount() const noexcept { return width * height; }
};

// Fills `grey` (size width * height, row by row) with the noise-free mean grey of every pixel.
// Refused (and `grey` left untouched) for a non-finite spot, sigma <= 0, a negative energy, an empty
// window or a buffer of the wrong size.
Status renderSpot(const Spot& spot, const PixelResponse& response, const PixelWindow& window,
                  std::span<double> grey);

// The same integral pixel by pixel, with no per-column caching: the reference the fast path is
// tested against, and the slow side of the benchmark.
Status renderSpotDirect(const Spot& spot, const PixelResponse& response, const PixelWindow& window,
                        std::span<double> grey);

// How one pixel's sensitive area departs from the nominal layout (the pixel response map of a real
// detector: the photodiode's position and size vary from pixel to pixel with the lithography).
// erfc from tables of quintic Hermite pieces (erfc in widths of 1/64 up to 6.25 and of 1/256 up to
// 10.25, log erfc in widths of 1/32 up to 14.25, std::erfc beyond): within 1.2e-14 (absolute) of
// std::erfc by construction, and beyond 6.25 within 6e-12 relative and strictly positive, at a
// fraction of its cost; the bounds are tested.
double erfcTabulated(double x) noexcept;

struct PixelPerturbation {
  double dxPx = 0.0;  // the whole area moved by (dx, dy)
  double dyPx = 0.0;
  double scale = 0.0;  // each rectangle's sides scaled by (1 + scale) about its own centre
};

// renderSpot() with pixel k's sensitive area perturbed by `perturbation[k]` (size width * height,
// row by row), erf per pixel edge from erfcTabulated() (each 1-D factor within 2.4e-14 of the exact
// one, so a pixel within 2e-14 of the spot's energy). The map breaks the separable outer product, so
// each pixel costs its own erf differences; only the box within 8 sigma + 1 px of the centre is
// integrated (outside it a pixel's share is below 1e-15) and the rest of the window is 0.
Status renderSpotPerturbed(const Spot& spot, const PixelResponse& response, const PixelWindow& window,
                           std::span<const PixelPerturbation> perturbation, std::span<double> grey);

// The pixels renderSpotPerturbed() integrates `spot` over within `window` (possibly empty): the
// others get exactly 0 of its light.
PixelWindow perturbedSupport(const Spot& spot, const PixelWindow& window) noexcept;

// renderSpotPerturbed()'s value of pixel (col, row) (its perturbation `p`) divided by the spot's
// energy, to the bit: spot.energy * perturbedPixelShare(...) is that pixel's grey. For a pixel in
// perturbedSupport(); the spot must be valid (renderSpotPerturbed's checks).
double perturbedPixelShare(const Spot& spot, const PixelResponse& response, const PixelPerturbation& p,
                           int col, int row) noexcept;

// Detector effects, each off by default, applied in this order to every pixel:
//   1. photon shot noise: electrons = Poisson(grey * electronsPerGrey), grey = electrons / gain;
//   2. + backgroundGrey (the mean dark/background level; its fluctuation is noiseStdGrey);
//   3. + Normal(0, noiseStdGrey) (read and background noise);
//   4. saturation: min(grey, fullWellGrey);
//   5. quantisation: round half away from zero to an integer grey level, then clamp at 0.
// Without quantisation a pixel may end negative (noise), as an analogue value would.
struct DetectorEffects {
  double electronsPerGrey = 0.0;  // > 0 turns shot noise on
  double backgroundGrey = 0.0;
  double noiseStdGrey = 0.0;
  double fullWellGrey = 0.0;  // > 0 turns saturation on
  bool quantise = false;

  Status validate() const;
};

// Applies `effects` in place; `random` is used only when shot or Gaussian noise is on.
Status applyDetector(const DetectorEffects& effects, Random& random, std::span<double> grey);

// One pixel of applyDetector(): `clean` is its noise-free grey and `shot` its Poisson constants,
// PoissonMean(clean * effects.electronsPerGrey), which a pixel that stays (a still star, frame after
// frame) keeps instead of the logs and exps of each draw's set-up; the same values and the same
// draws from `random` as applyDetector() makes for that pixel, to the bit. `effects` must be valid
// (validate()).
double detectPixel(const DetectorEffects& effects, const PoissonMean& shot, double clean,
                   Random& random) noexcept;

// The probability that a pixel of noise-free grey `clean` ends at or above `threshold` after
// `effects` (with quantisation: rounds to at least the first grey level >= threshold), the
// Poisson electrons and the Normal noise convolved exactly; saturation is left out (it can only
// lower the probability). `effects` must be valid.
double probabilityAtOrAbove(const DetectorEffects& effects, double clean, double threshold);

// The noise-free grey below which a pixel reaches `threshold` with a probability under
// `probability` (in (0, 0.5)); -infinity when even a dark pixel (clean 0) reaches it that often.
// The probability grows with the clean grey, so every pixel below the floor is under it.
Result<double> thresholdReachFloor(const DetectorEffects& effects, double threshold, double probability);

// One value of toGreyLevels().
std::uint16_t toGreyLevel(double grey) noexcept;

// Rounds to the sensor's grey levels: round half away from zero, clamped to [0, 65535]; NaN gives 0.
// `out` must have grey.size() entries.
Status toGreyLevels(std::span<const double> grey, std::span<std::uint16_t> out);

}  // namespace sb::analysis
