#include "analysis/pixel_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "analysis/enum_names.h"

namespace sb::analysis {

namespace {

constexpr int kChunk = 64;
constexpr double kInvSqrt2 = 0.70710678118654752440;

// erf(b) - erf(a) for a <= b, from erfc of |t| so that two far tails on one side keep their
// relative accuracy instead of cancelling as 1 - 1.
double erfDifference(double a, double b) noexcept {
  if (a >= 0.0) return std::erfc(a) - std::erfc(b);
  if (b <= 0.0) return std::erfc(-b) - std::erfc(-a);
  return 2.0 - std::erfc(b) - std::erfc(-a);
}

// Same, from the two edges' precomputed erfc(|t|) and the edges' signs.
double erfDifferenceFromTails(double a, double tailA, double b, double tailB) noexcept {
  if (a >= 0.0) return tailA - tailB;
  if (b <= 0.0) return tailB - tailA;
  return 2.0 - tailB - tailA;
}

// out[i] = the fraction of a 1-D Gaussian (centre, sigma) falling in [first+i+lo, first+i+hi].
void axisFactors(double centre, double sigma, int first, int count, double lo, double hi,
                 double* out) noexcept {
  const double scale = kInvSqrt2 / sigma;
  if (lo == -0.5 && hi == 0.5) {
    // Full width: neighbouring pixels share an edge, one erfc per edge.
    double prevT = (static_cast<double>(first) - 0.5 - centre) * scale;
    double prevTail = std::erfc(std::fabs(prevT));
    for (int i = 0; i < count; ++i) {
      const double t = (static_cast<double>(first + i) + 0.5 - centre) * scale;
      const double tail = std::erfc(std::fabs(t));
      out[i] = 0.5 * erfDifferenceFromTails(prevT, prevTail, t, tail);
      prevT = t;
      prevTail = tail;
    }
    return;
  }
  for (int i = 0; i < count; ++i) {
    const double c = static_cast<double>(first + i) - centre;
    out[i] = 0.5 * erfDifference((c + lo) * scale, (c + hi) * scale);
  }
}

// A quintic Hermite table of a smooth f on [start, start + intervals / perUnit]: per interval, the
// interpolant of f and its first two derivatives at the interval's ends, stored as polynomial
// coefficients in the interval's own coordinate u in [0, 1). Its error is at most
// max|f^(6)| h^6 / 46080 (h = 1 / perUnit), plus rounding. `node(x, f, f', f'')` gives the exact
// values at a node.
class HermiteTable {
 public:
  template <class Node>
  HermiteTable(double start, int perUnit, int intervals, Node node)
      : start_(start),
        perUnit_(perUnit),
        end_(start + static_cast<double>(intervals) / perUnit),
        coefficients_(static_cast<std::size_t>(intervals)) {
    const double h = 1.0 / perUnit;
    const auto scaledNode = [&](int i, double& f, double& d, double& s) {
      node(start + i * h, f, d, s);
      d *= h;      // h f'(x)
      s *= h * h;  // h^2 f''(x)
    };
    double f0 = 0.0, d0 = 0.0, s0 = 0.0;
    scaledNode(0, f0, d0, s0);
    for (int i = 0; i < intervals; ++i) {
      double f1 = 0.0, d1 = 0.0, s1 = 0.0;
      scaledNode(i + 1, f1, d1, s1);
      const double df = f1 - f0;
      auto& c = coefficients_[static_cast<std::size_t>(i)];
      c[0] = f0;
      c[1] = d0;
      c[2] = 0.5 * s0;
      c[3] = 10.0 * df - 6.0 * d0 - 4.0 * d1 - 0.5 * (3.0 * s0 - s1);
      c[4] = -15.0 * df + 8.0 * d0 + 7.0 * d1 + 0.5 * (3.0 * s0 - 2.0 * s1);
      c[5] = 6.0 * df - 3.0 * (d0 + d1) + 0.5 * (s1 - s0);
      f0 = f1;
      d0 = d1;
      s0 = s1;
    }
  }

  double end() const noexcept { return end_; }

  // start <= x < end().
  double operator()(double x) const noexcept {
    const double scaled = (x - start_) * perUnit_;
    const int i = static_cast<int>(scaled);
    const double u = scaled - i;
    const auto& c = coefficients_[static_cast<std::size_t>(i)];
    // Estrin's scheme: three independent pairs instead of Horner's chain of five, half the
    // latency (the render's cost); the same polynomial, rounded differently by ~1 ulp.
    const double u2 = u * u;
    return (c[0] + u * c[1]) + u2 * ((c[2] + u * c[3]) + u2 * (c[4] + u * c[5]));
  }

 private:
  double start_;
  double perUnit_;
  double end_;
  std::vector<std::array<double, 6>> coefficients_;
};

// erfc(x) for x >= 0 from three tables. On [0, 6.25], erfc in intervals of 1/64: error at most
// max|erfc^(6)| h^6 / 46080 = 37 * 64^-6 / 46080 < 1.2e-14 absolute. Beyond, erfc < 1e-18 (the far
// pixels of a spot's box), a relative bound is what counts, and the tail must stay strictly
// positive: a far pixel's share of 0 or less would change whether the detector draws its Poisson
// variate at all (and so every later draw). On [6.25, 10.25] erfc itself in intervals of 1/256,
// relative error at most (2x)^6 h^6 / 46080 < 6e-12; on [10.25, 14.25] log erfc in intervals of 1/32,
// then exp (relative error < 1e-13: the interpolant's < 1e-16 plus the rounding of a log of
// -100 .. -210 and its exp); beyond 14.25 (erfc < 1e-89) std::erfc itself. The exact erfc costs two
// exp a call (~45 ns); a table a read and five multiply-adds.
class ErfcTable {
 public:
  static constexpr double kCoreEnd = 6.25;

  ErfcTable()
      : core_(0.0, 64, 400, erfcNode),
        nearTail_(kCoreEnd, 256, 1024, erfcNode),
        logTail_(nearTail_.end(), 32, 128, [](double x, double& f, double& d, double& s) {
          // L = log erfc, L' = -g / erfc, L'' = -2 x L' - L'^2; g / erfc from the exact erfc.
          const double e = std::erfc(x);
          f = std::log(e);
          d = -kTwoOverSqrtPi * std::exp(-x * x) / e;
          s = -2.0 * x * d - d * d;
        }) {}

  // x >= 0 (the callers pass |t|).
  double operator()(double x) const noexcept {
    if (x < kCoreEnd) return core_(x);
    if (x < nearTail_.end()) return nearTail_(x);
    if (x < logTail_.end()) return std::exp(logTail_(x));
    return std::erfc(x);  // also NaN
  }

 private:
  static constexpr double kTwoOverSqrtPi = 1.12837916709551257390;

  static void erfcNode(double x, double& f, double& d, double& s) {
    const double g = kTwoOverSqrtPi * std::exp(-x * x);
    f = std::erfc(x);
    d = -g;           // erfc'
    s = 2.0 * x * g;  // erfc''
  }

  HermiteTable core_;
  HermiteTable nearTail_;
  HermiteTable logTail_;
};

// Built once, immutable afterwards (thread-safe initialisation of a function-local static).
const ErfcTable& erfcTable() {
  static const ErfcTable table;
  return table;
}

// erfDifference() with the tabulated erfc.
double erfDifferenceTabulated(const ErfcTable& erfc, double a, double b) noexcept {
  if (a >= 0.0) return erfc(a) - erfc(b);
  if (b <= 0.0) return erfc(-b) - erfc(-a);
  return 2.0 - erfc(b) - erfc(-a);
}

}  // namespace

Status validateSpot(const Spot& spot) {
  if (!std::isfinite(spot.x0Px) || !std::isfinite(spot.y0Px))
    return fail(Errc::InvalidArgument, "spot position must be finite");
  if (!std::isfinite(spot.sigmaPx) || !(spot.sigmaPx > 0.0))
    return fail(Errc::InvalidArgument,
                "spot sigma must be finite and > 0 px, got " + std::to_string(spot.sigmaPx));
  if (!std::isfinite(spot.sigmaYPx) || spot.sigmaYPx < 0.0)
    return fail(Errc::InvalidArgument, "spot sigma along y must be finite and >= 0 px (0: round), got " +
                                           std::to_string(spot.sigmaYPx));
  if (!std::isfinite(spot.energy) || spot.energy < 0.0)
    return fail(Errc::InvalidArgument,
                "spot energy must be finite and >= 0, got " + std::to_string(spot.energy));
  return {};
}

namespace {

Status validateInputs(const Spot& spot, const PixelWindow& window, std::size_t bufferSize) {
  if (auto ok = validateSpot(spot); !ok) return ok;
  if (window.width < 1 || window.height < 1)
    return fail(Errc::InvalidArgument, "pixel window must be at least 1 x 1, got " +
                                           std::to_string(window.width) + " x " +
                                           std::to_string(window.height));
  if (bufferSize != static_cast<std::size_t>(window.width) * static_cast<std::size_t>(window.height))
    return fail(Errc::InvalidArgument, "grey buffer holds " + std::to_string(bufferSize) +
                                           " pixels, the window " + std::to_string(window.pixelCount()));
  return {};
}

}  // namespace

constexpr EnumNames<SensitiveArea, 7> kSensitiveAreaNames{{
    {SensitiveArea::Full, "full"},
    {SensitiveArea::Left, "left"},
    {SensitiveArea::Right, "right"},
    {SensitiveArea::Top, "top"},
    {SensitiveArea::Bottom, "bottom"},
    {SensitiveArea::CentredSquare, "centred-square"},
    {SensitiveArea::LShape, "l-shape"},
}};
static_assert(listsEveryEnumerator(kSensitiveAreaNames));

std::string_view toString(SensitiveArea area) noexcept {
  return nameOf(kSensitiveAreaNames, area, "unknown");
}

Result<SensitiveArea> parseSensitiveArea(std::string_view text) {
  if (auto area = valueOf(kSensitiveAreaNames, text)) return *area;
  if (text == "square" || text == "centre" || text == "center") return SensitiveArea::CentredSquare;
  if (text == "l") return SensitiveArea::LShape;
  return fail(Errc::InvalidArgument,
              "sensitive area must be one of full, left, right, top, bottom, centred-square, "
              "l-shape; got '" +
                  std::string(text) + "'");
}

Result<PixelResponse> PixelResponse::make(SensitiveArea area, double fillFactor) {
  if (!std::isfinite(fillFactor) || !(fillFactor > 0.0) || fillFactor > 1.0)
    return fail(Errc::InvalidArgument, "fill factor must be in (0, 1], got " + std::to_string(fillFactor));
  if (area == SensitiveArea::Full && fillFactor != 1.0)
    return fail(Errc::InvalidArgument,
                "a full sensitive area has fill factor 1, got " + std::to_string(fillFactor));
  PixelResponse response;
  response.area_ = area;
  response.fillFactor_ = fillFactor;
  response.rectCount_ = 1;
  PixelRect& r = response.rects_[0];
  const double ff = fillFactor;
  switch (area) {
    case SensitiveArea::Full:
      break;
    case SensitiveArea::Right:
      r.x0 = 0.5 - ff;
      break;
    case SensitiveArea::Left:
      r.x1 = -0.5 + ff;
      break;
    case SensitiveArea::Top:
      r.y0 = 0.5 - ff;
      break;
    case SensitiveArea::Bottom:
      r.y1 = -0.5 + ff;
      break;
    case SensitiveArea::CentredSquare: {
      const double half = 0.5 * std::sqrt(ff);
      r = PixelRect{-half, half, -half, half};
      break;
    }
    case SensitiveArea::LShape: {
      const double w = 1.0 - std::sqrt(1.0 - ff);
      // Bottom strip over the full width, then the left strip above it: disjoint, union = the L.
      r = PixelRect{-0.5, 0.5, -0.5, -0.5 + w};
      if (w < 1.0) {
        response.rects_[1] = PixelRect{-0.5, -0.5 + w, -0.5 + w, 0.5};
        response.rectCount_ = 2;
      }
      break;
    }
  }
  return response;
}

Result<PixelResponse> PixelResponse::lShape(double fillFactor, double aspect) {
  if (!std::isfinite(fillFactor) || !(fillFactor > 0.0) || !(fillFactor < 1.0))
    return fail(Errc::InvalidArgument,
                "an L-shaped area needs a fill factor in (0, 1), got " + std::to_string(fillFactor));
  if (!std::isfinite(aspect) || !(aspect > 0.0))
    return fail(Errc::InvalidArgument, "L-shape aspect must be > 0, got " + std::to_string(aspect));
  const double cut = 1.0 - fillFactor;
  const double cutX = std::sqrt(cut * aspect);
  const double cutY = std::sqrt(cut / aspect);
  if (cutX > 1.0 || cutY > 1.0)
    return fail(Errc::InvalidArgument, "L-shape aspect " + std::to_string(aspect) + " at fill factor " +
                                           std::to_string(fillFactor) + " cuts wider than the pixel");
  PixelResponse response;
  response.area_ = SensitiveArea::LShape;
  response.fillFactor_ = fillFactor;
  // The full-height left part, then the part below the cut corner: disjoint, union = the L.
  response.rects_[0] = PixelRect{-0.5, 0.5 - cutX, -0.5, 0.5};
  response.rects_[1] = PixelRect{0.5 - cutX, 0.5, -0.5, 0.5 - cutY};
  response.rectCount_ = 2;
  return response;
}

PixelResponse PixelResponse::perturbed(double dx, double dy, double scale) const noexcept {
  PixelResponse out = *this;
  for (int j = 0; j < rectCount_; ++j) {
    PixelRect& r = out.rects_[j];
    const double mx = 0.5 * (r.x0 + r.x1) + dx, hx = 0.5 * (r.x1 - r.x0) * (1.0 + scale);
    const double my = 0.5 * (r.y0 + r.y1) + dy, hy = 0.5 * (r.y1 - r.y0) * (1.0 + scale);
    r = PixelRect{mx - hx, mx + hx, my - hy, my + hy};
  }
  return out;
}

PixelResponse PixelResponse::mirroredY() const noexcept {
  PixelResponse out = *this;
  for (int j = 0; j < rectCount_; ++j) {
    PixelRect& r = out.rects_[j];
    r = PixelRect{r.x0, r.x1, -r.y1, -r.y0};
  }
  return out;
}

Status renderSpot(const Spot& spot, const PixelResponse& response, const PixelWindow& window,
                  std::span<double> grey) {
  if (auto ok = validateInputs(spot, window, grey.size()); !ok) return ok;
  std::array<std::array<double, kChunk>, 2> fx{};
  std::array<std::array<double, kChunk>, 2> fy{};
  const int rects = response.rectCount();
  for (int c0 = 0; c0 < window.width; c0 += kChunk) {
    const int nc = std::min(kChunk, window.width - c0);
    for (int j = 0; j < rects; ++j) {
      const PixelRect& r = response.rects()[j];
      axisFactors(spot.x0Px, spot.sigmaPx, window.col0 + c0, nc, r.x0, r.x1, fx[j].data());
    }
    for (int r0 = 0; r0 < window.height; r0 += kChunk) {
      const int nr = std::min(kChunk, window.height - r0);
      for (int j = 0; j < rects; ++j) {
        const PixelRect& r = response.rects()[j];
        axisFactors(spot.y0Px, spot.sigmaY(), window.row0 + r0, nr, r.y0, r.y1, fy[j].data());
      }
      for (int row = 0; row < nr; ++row) {
        double* out = grey.data() + static_cast<std::size_t>(r0 + row) * window.width + c0;
        const double wy0 = spot.energy * fy[0][row];
        if (rects == 1) {
          for (int col = 0; col < nc; ++col) out[col] = wy0 * fx[0][col];
        } else {
          const double wy1 = spot.energy * fy[1][row];
          for (int col = 0; col < nc; ++col) out[col] = wy0 * fx[0][col] + wy1 * fx[1][col];
        }
      }
    }
  }
  return {};
}

PixelWindow perturbedSupport(const Spot& spot, const PixelWindow& window) noexcept {
  // Beyond kSupportSigmas sigma (plus the largest shift a map can have) a pixel's share is below
  // 1e-15 of the spot: only the box around the centre is integrated.
  constexpr double kSupportSigmas = 8.0;
  const double reachX = kSupportSigmas * spot.sigmaPx + 1.0;
  const double reachY = kSupportSigmas * spot.sigmaY() + 1.0;
  const int c0 = std::max(window.col0, static_cast<int>(std::floor(spot.x0Px - reachX)));
  const int c1 = std::min(window.col0 + window.width - 1, static_cast<int>(std::ceil(spot.x0Px + reachX)));
  const int r0 = std::max(window.row0, static_cast<int>(std::floor(spot.y0Px - reachY)));
  const int r1 = std::min(window.row0 + window.height - 1, static_cast<int>(std::ceil(spot.y0Px + reachY)));
  return PixelWindow{c0, r0, std::max(0, c1 - c0 + 1), std::max(0, r1 - r0 + 1)};
}

double perturbedPixelShare(const Spot& spot, const PixelResponse& response, const PixelPerturbation& p,
                           int col, int row) noexcept {
  const double scale = kInvSqrt2 / spot.sigmaPx;
  const double scaleY = kInvSqrt2 / spot.sigmaY();
  const ErfcTable& erfc = erfcTable();
  const double dx = static_cast<double>(col) - spot.x0Px;
  const double dy = static_cast<double>(row) - spot.y0Px;
  double sum = 0.0;
  for (int j = 0; j < response.rectCount(); ++j) {
    const PixelRect& r = response.rects()[j];
    const double mx = 0.5 * (r.x0 + r.x1) + p.dxPx, hx = 0.5 * (r.x1 - r.x0) * (1.0 + p.scale);
    const double my = 0.5 * (r.y0 + r.y1) + p.dyPx, hy = 0.5 * (r.y1 - r.y0) * (1.0 + p.scale);
    sum += 0.25 * erfDifferenceTabulated(erfc, (dx + mx - hx) * scale, (dx + mx + hx) * scale) *
           erfDifferenceTabulated(erfc, (dy + my - hy) * scaleY, (dy + my + hy) * scaleY);
  }
  return sum;
}

Status renderSpotPerturbed(const Spot& spot, const PixelResponse& response, const PixelWindow& window,
                           std::span<const PixelPerturbation> perturbation, std::span<double> grey) {
  if (auto ok = validateInputs(spot, window, grey.size()); !ok) return ok;
  if (perturbation.size() != grey.size())
    return fail(Errc::InvalidArgument, "pixel perturbation map holds " + std::to_string(perturbation.size()) +
                                           " pixels, the window " + std::to_string(window.pixelCount()));
  std::fill(grey.begin(), grey.end(), 0.0);
  const PixelWindow box = perturbedSupport(spot, window);
  for (int row = box.row0; row < box.row0 + box.height; ++row) {
    for (int col = box.col0; col < box.col0 + box.width; ++col) {
      const auto k = static_cast<std::size_t>(row - window.row0) * window.width + (col - window.col0);
      grey[k] = spot.energy * perturbedPixelShare(spot, response, perturbation[k], col, row);
    }
  }
  return {};
}

double erfcTabulated(double x) noexcept {
  return x >= 0.0 ? erfcTable()(x) : 2.0 - erfcTable()(-x);
}

Status renderSpotDirect(const Spot& spot, const PixelResponse& response, const PixelWindow& window,
                        std::span<double> grey) {
  if (auto ok = validateInputs(spot, window, grey.size()); !ok) return ok;
  const double scale = kInvSqrt2 / spot.sigmaPx;
  const double scaleY = kInvSqrt2 / spot.sigmaY();
  for (int row = 0; row < window.height; ++row) {
    const double dy = static_cast<double>(window.row0 + row) - spot.y0Px;
    for (int col = 0; col < window.width; ++col) {
      const double dx = static_cast<double>(window.col0 + col) - spot.x0Px;
      double sum = 0.0;
      for (int j = 0; j < response.rectCount(); ++j) {
        const PixelRect& r = response.rects()[j];
        sum += 0.25 * erfDifference((dx + r.x0) * scale, (dx + r.x1) * scale) *
               erfDifference((dy + r.y0) * scaleY, (dy + r.y1) * scaleY);
      }
      grey[static_cast<std::size_t>(row) * window.width + col] = spot.energy * sum;
    }
  }
  return {};
}

Status DetectorEffects::validate() const {
  auto finiteNonNegative = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (!finiteNonNegative(electronsPerGrey))
    return fail(Errc::InvalidArgument,
                "electrons per grey must be finite and >= 0, got " + std::to_string(electronsPerGrey));
  if (!std::isfinite(backgroundGrey)) return fail(Errc::InvalidArgument, "background must be finite");
  if (!finiteNonNegative(noiseStdGrey))
    return fail(Errc::InvalidArgument,
                "noise std must be finite and >= 0, got " + std::to_string(noiseStdGrey));
  if (!finiteNonNegative(fullWellGrey))
    return fail(Errc::InvalidArgument,
                "full well must be finite and >= 0 (0 = off), got " + std::to_string(fullWellGrey));
  return {};
}

namespace {

// std::round (half away from zero, the sign of a zero kept) to the bit without the libm call, which
// was a tenth of the detector's time: below 2^52 the truncation through int64 is exact, and so is
// v minus it.
double roundHalfAway(double v) noexcept {
  if (!(std::fabs(v) < 4503599627370496.0)) return std::round(v);  // large, infinite or NaN
  const double t = static_cast<double>(static_cast<std::int64_t>(v));
  const double fraction = v - t;
  if (fraction >= 0.5) return t + 1.0;
  if (fraction <= -0.5) return t - 1.0;
  return std::copysign(t, v);
}

// Steps 2-5 of the detector effects on one pixel, after its shot noise.
double afterShotNoise(const DetectorEffects& effects, Random& random, double v) noexcept {
  v += effects.backgroundGrey;
  if (effects.noiseStdGrey > 0.0) v += effects.noiseStdGrey * random.normal();
  if (effects.fullWellGrey > 0.0) v = std::min(v, effects.fullWellGrey);
  if (effects.quantise) v = std::max(0.0, roundHalfAway(v));
  return v;
}

double finiteOrZero(double g) noexcept {
  return std::isfinite(g) ? g : 0.0;
}

}  // namespace

Status applyDetector(const DetectorEffects& effects, Random& random, std::span<double> grey) {
  if (auto ok = effects.validate(); !ok) return ok;
  const bool shot = effects.electronsPerGrey > 0.0;
  for (double& g : grey) {
    double v = finiteOrZero(g);
    if (shot) {
      v = static_cast<double>(random.poisson(v * effects.electronsPerGrey)) / effects.electronsPerGrey;
    }
    g = afterShotNoise(effects, random, v);
  }
  return {};
}

double detectPixel(const DetectorEffects& effects, const PoissonMean& shot, double clean,
                   Random& random) noexcept {
  const double v = effects.electronsPerGrey > 0.0
                       ? static_cast<double>(random.poisson(shot)) / effects.electronsPerGrey
                       : finiteOrZero(clean);
  return afterShotNoise(effects, random, v);
}

double probabilityAtOrAbove(const DetectorEffects& effects, double clean, double threshold) {
  // The value before rounding that the pixel must reach: round half away from zero gives at least
  // level k >= 1 exactly from k - 0.5 on, and the clamp at 0 meets any threshold <= 0.
  double level = threshold;
  if (effects.quantise) {
    const double k = std::ceil(threshold);
    if (k <= 0.0) return 1.0;
    level = k - 0.5;
  }
  const double needed = level - effects.backgroundGrey;  // what light and noise must supply
  const double sigma = effects.noiseStdGrey;
  const auto upperTail = [&](double supplied) {  // P(supplied + Normal(0, sigma) >= needed)
    if (sigma <= 0.0) return supplied >= needed ? 1.0 : 0.0;
    return 0.5 * std::erfc((needed - supplied) * kInvSqrt2 / sigma);
  };
  const double grey = finiteOrZero(clean);
  if (!(effects.electronsPerGrey > 0.0)) return upperTail(grey);
  const double mean = std::max(0.0, grey) * effects.electronsPerGrey;
  if (mean == 0.0) return upperTail(0.0);
  // Sum over the electron counts that carry weight: +-12 standard deviations and 30 counts more
  // (the Poisson's tails beyond hold less than 1e-30), far below any probability this is asked
  // about, and the cost bounded for any mean.
  const double spread = 12.0 * std::sqrt(mean) + 30.0;
  const auto first = static_cast<std::int64_t>(std::max(0.0, std::floor(mean - spread)));
  const auto last = static_cast<std::int64_t>(std::ceil(mean + spread));
  const double logMean = std::log(mean);
  double sum = 0.0;
  for (std::int64_t n = first; n <= last; ++n) {
    const double count = static_cast<double>(n);
    const double weight = std::exp(count * logMean - mean - std::lgamma(count + 1.0));
    sum += weight * upperTail(count / effects.electronsPerGrey);
  }
  return std::min(1.0, sum);
}

Result<double> thresholdReachFloor(const DetectorEffects& effects, double threshold, double probability) {
  if (auto ok = effects.validate(); !ok) return tl::unexpected(ok.error());
  if (!(probability > 0.0 && probability < 0.5))
    return fail(Errc::InvalidArgument,
                "threshold reach: the probability must be in (0, 0.5), got " + std::to_string(probability));
  if (!std::isfinite(threshold))
    return fail(Errc::InvalidArgument, "threshold reach: the threshold must be finite");
  constexpr double kNever = -std::numeric_limits<double>::infinity();
  if (probabilityAtOrAbove(effects, 0.0, threshold) >= probability) return kNever;
  // A clean grey at the needed level reaches it about half the time: the floor is below it.
  double below = 0.0;
  double above = std::max(1.0, std::ceil(threshold) + std::fabs(effects.backgroundGrey));
  while (probabilityAtOrAbove(effects, above, threshold) < probability) above *= 2.0;
  for (int i = 0; i < 60 && above - below > 1e-10 * above; ++i) {
    const double middle = 0.5 * (below + above);
    (probabilityAtOrAbove(effects, middle, threshold) < probability ? below : above) = middle;
  }
  return below;
}

std::uint16_t toGreyLevel(double grey) noexcept {
  const double clamped = std::isnan(grey) ? 0.0 : std::clamp(roundHalfAway(grey), 0.0, 65535.0);
  return static_cast<std::uint16_t>(clamped);
}

Status toGreyLevels(std::span<const double> grey, std::span<std::uint16_t> out) {
  if (grey.size() != out.size())
    return fail(Errc::InvalidArgument, "grey level buffer holds " + std::to_string(out.size()) +
                                           " pixels, the image " + std::to_string(grey.size()));
  for (std::size_t i = 0; i < grey.size(); ++i) out[i] = toGreyLevel(grey[i]);
  return {};
}

}  // namespace sb::analysis
