#include "devices/sim/sensor_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>

#include "analysis/centroid.h"

namespace sb::devices::sim {
namespace {

// Vega (A0V, V = 0) absolute fluxes at the Johnson-Cousins effective wavelengths, Bessell, Castelli
// & Plez 1998 (A&A 333, 231), table A2: {wavelength nm, f_lambda in 1e-11 erg cm^-2 s^-1 A^-1}.
struct ZeroPoint {
  double lambdaNm;
  double fLambda;
};
constexpr std::array<ZeroPoint, 6> kVega{
    {{366.0, 417.5}, {438.0, 632.0}, {545.0, 363.1}, {641.0, 217.7}, {798.0, 112.6}, {1220.0, 31.47}}};

constexpr double kPlanckTimesC = 1.98644586e-25;  // h c, J m

// Photons s^-1 m^-2 nm^-1 of Vega at `lambdaNm`: f_lambda (1 erg cm^-2 s^-1 A^-1 = 1e-2 W m^-2 nm^-1)
// divided by the photon energy h c / lambda, linear between the tabulated bands, 0 outside them.
double vegaPhotonDensity(double lambdaNm) {
  const auto photons = [](const ZeroPoint& p) {
    return p.fLambda * 1e-11 * 1e-2 * (p.lambdaNm * 1e-9) / kPlanckTimesC;
  };
  if (lambdaNm < kVega.front().lambdaNm || lambdaNm > kVega.back().lambdaNm) return 0.0;
  for (std::size_t i = 1; i < kVega.size(); ++i) {
    if (lambdaNm <= kVega[i].lambdaNm) {
      const double t = (lambdaNm - kVega[i - 1].lambdaNm) / (kVega[i].lambdaNm - kVega[i - 1].lambdaNm);
      return photons(kVega[i - 1]) + t * (photons(kVega[i]) - photons(kVega[i - 1]));
    }
  }
  return 0.0;
}

// splitmix64's finaliser: a well-mixed 64-bit hash of a 64-bit key.
std::uint64_t mix64(std::uint64_t z) noexcept {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A bell-shaped variate of mean 0 and std 1 from one hash: the Irwin-Hall sum of its four 16-bit
// quarters (bounded at +-3.46, which keeps a map's extreme pixels physical).
double bell(std::uint64_t h) noexcept {
  double sum = 0.0;
  for (int i = 0; i < 4; ++i) sum += static_cast<double>((h >> (16 * i)) & 0xffffU) * (1.0 / 65536.0);
  return (sum - 2.0) * 1.7320508075688772;
}

// A triangular variate of mean 0 and std 1 (the sum of two 32-bit halves), bounded at +-2.45: a
// lithographic placement error has no long tail.
double triangular(std::uint64_t h) noexcept {
  const double a = static_cast<double>(h & 0xffffffffU) * 0x1.0p-32;
  const double b = static_cast<double>(h >> 32) * 0x1.0p-32;
  return (a + b - 1.0) * 2.449489742783178;
}

bool finite(double v) {
  return std::isfinite(v);
}

// Refusals name the field, so a wrong configuration says which value to fix.
Status bad(const std::string& what) {
  return fail(Errc::InvalidArgument, "simulated sensor: " + what);
}

}  // namespace

SensorModel::SensorModel(const SensorSimParams& params, analysis::BenchGeometry geometry,
                         analysis::PixelResponse response)
    : params_(params), geometry_(std::move(geometry)), response_(response) {
  electronsPerDn_ = params_.photometry.electronsPerDn();
  adcMaxDn_ = params_.photometry.adcMaxDn();
  const double readGrey = params_.noise.readNoiseE / electronsPerDn_;
  noiseStdGrey_ = std::hypot(params_.noise.backgroundStdGrey, readGrey);
  effects_.electronsPerGrey = params_.noise.shotNoise ? electronsPerDn_ : 0.0;
  effects_.backgroundGrey = params_.noise.backgroundMeanGrey;
  effects_.noiseStdGrey = noiseStdGrey_;
  effects_.fullWellGrey =
      std::min(params_.photometry.fullWellE / electronsPerDn_, static_cast<double>(adcMaxDn_));
  effects_.quantise = true;

  const auto& ph = params_.photometry;
  const int lo = ph.sensorBandLoNm;
  const int hi = ph.sensorBandHiNm;
  const auto qe = [&](double nm) {
    return ph.qeAtLo + (ph.qeAtHi - ph.qeAtLo) * (nm - lo) / static_cast<double>(hi - lo);
  };
  cumulativeRate_.assign(static_cast<std::size_t>(hi - lo + 1), 0.0);
  for (int nm = lo + 1; nm <= hi; ++nm) {
    // Trapezoid over each 1 nm step of QE x photon density.
    const double a = qe(nm - 1.0) * vegaPhotonDensity(nm - 1.0);
    const double c = qe(nm) * vegaPhotonDensity(nm);
    cumulativeRate_[static_cast<std::size_t>(nm - lo)] =
        cumulativeRate_[static_cast<std::size_t>(nm - lo - 1)] + 0.5 * (a + c);
  }
}

Result<SensorModel> SensorModel::create(const SensorSimParams& params) {
  if (auto ok = params.validate(); !ok) return tl::unexpected(ok.error());
  const auto& o = params.optics;
  const auto g = analysis::BenchGeometryParams::fromOptics(o, params.axisSigns);
  if (!g) return fail(Errc::InvalidArgument, "simulated sensor: " + g.error().message);
  auto geometry = analysis::BenchGeometry::create(*g);
  if (!geometry) return fail(Errc::InvalidArgument, "simulated sensor optics: " + geometry.error().message);
  const auto& px = params.pixel;
  auto response = px.area == analysis::SensitiveArea::LShape && px.fillFactor < 1.0
                      ? analysis::PixelResponse::lShape(px.fillFactor, px.lShapeAspect)
                      : analysis::PixelResponse::make(px.area, px.fillFactor);
  if (!response) return fail(Errc::InvalidArgument, "simulated sensor pixel: " + response.error().message);
  if (px.mirrorY) *response = response->mirroredY();
  SensorModel model(params, std::move(*geometry), *response);
  const auto floor =
      analysis::thresholdReachFloor(model.effects_, params.onBoard.thresholdGrey, kThresholdReachProbability);
  if (!floor) return fail(floor.error().code, "simulated sensor detector: " + floor.error().message);
  model.thresholdReachFloorGrey_ = *floor;
  model.focalPx_ = g->focalPx;
  model.halfFieldRad_ = 0.5 * o.fieldOfViewDeg * std::numbers::pi / 180.0;
  model.mapSeed_ = params.map.mapSeed != 0 ? params.map.mapSeed : mix64(params.seed ^ 0x6d61702d73656564ULL);
  if (const auto& design = params.onBoard.designMagnitude) {
    // Rounding lifts a mean of threshold - 0.5 to the threshold half the time: beyond that, most
    // frames of a star at a pixel's edge would be flagged and rejected.
    const double border = model.worstBorderGrey(*design) + params.noise.backgroundMeanGrey;
    const double limit = params.onBoard.thresholdGrey - 0.5;
    if (border >= limit)
      return fail(
          Errc::InvalidArgument,
          "simulated sensor: " +
              fmt::format(
                  "the {} x {} centroid window cuts the design star (magnitude {}): at worst a border pixel "
                  "gets {:.2f} grey (threshold {}), so a star near a pixel's edge would be flagged 'touches "
                  "window "
                  "edge' in most frames and the campaign could not collect them (pixel.sigmaPx {} is too "
                  "wide "
                  "for this window: the paper's Table 1 spot of 0.50 px needs a 7 x 7 window)",
                  params.onBoard.centroidWindowPx, params.onBoard.centroidWindowPx, *design, border,
                  params.onBoard.thresholdGrey, params.pixel.sigmaPx));
  }
  return model;
}

PixelMapEntry pixelMapEntry(const SensorPixelMapParams& map, std::uint64_t seed, int col, int row) noexcept {
  PixelMapEntry e;
  const std::uint64_t key = mix64(seed ^ (static_cast<std::uint64_t>(static_cast<std::uint32_t>(col)) << 32) ^
                                  static_cast<std::uint64_t>(static_cast<std::uint32_t>(row)));
  if (map.centreScatterPx > 0.0) {
    e.shape.dxPx = map.centreScatterPx * triangular(mix64(key + 1));
    e.shape.dyPx = map.centreScatterPx * triangular(mix64(key + 2));
  }
  e.shape.dxPx += (col % 2 == 0 ? 1.0 : -1.0) * map.sharedOffsetXPx;
  e.shape.dyPx += (row % 2 == 0 ? 1.0 : -1.0) * map.sharedOffsetYPx;
  if (map.fillFactorScatter > 0.0) e.shape.scale = map.fillFactorScatter * triangular(mix64(key + 3));
  if (map.prnu > 0.0) e.gain = 1.0 + map.prnu * bell(mix64(key + 4));
  if (map.dsnuGrey > 0.0) e.darkGrey = map.dsnuGrey * bell(mix64(key + 5));
  if (map.hotPixelFraction > 0.0) {
    const double u = static_cast<double>(mix64(key + 6) >> 11) * 0x1.0p-53;
    if (u < map.hotPixelFraction) {
      e.hot = true;
      e.darkGrey += map.hotPixelGrey;
    }
  }
  return e;
}

SensorModel::LocalPsf SensorModel::localPsf(double xPx, double yPx) const {
  LocalPsf psf;
  psf.coreSigmaPx = params_.pixel.sigmaPx;
  psf.coreSigmaYPx = params_.pixel.sigmaPx;
  psf.comaSigmaPx = params_.field.comaSigmaPx;
  const auto& f = params_.field;
  if (!f.any()) return psf;
  const double dx = xPx - params_.optics.principalXPx, dy = yPx - params_.optics.principalYPx;
  const double r = std::hypot(dx, dy);
  const double theta = std::atan(r / focalPx_);
  const double t = theta / halfFieldRad_;
  psf.illumination =
      std::max(0.0, std::pow(std::cos(theta), f.illuminationCosPower) * (1.0 - f.vignettingAtEdge * t * t));
  const double edgePx = focalPx_ * std::tan(halfFieldRad_);
  const double tilt = std::sqrt(std::max(0.25, 1.0 + f.focalPlaneTiltAtEdge * dx / edgePx));
  const double core = params_.pixel.sigmaPx * (1.0 + f.sigmaGrowthAtEdge * t * t) * tilt;
  const double cos2Phi = r > 0.0 ? (dx * dx - dy * dy) / (r * r) : 0.0;
  const double astig = f.astigmatismOnAxis - f.astigmatismAtEdge * t * t * cos2Phi;
  psf.coreSigmaPx = core * std::sqrt(std::max(0.25, 1.0 - astig));
  psf.coreSigmaYPx = core * std::sqrt(std::max(0.25, 1.0 + astig));
  if (f.comaWeightAtEdge > 0.0 && r > 0.0) {
    psf.comaWeight = std::min(0.5, f.comaWeightAtEdge * t);
    const double shift = f.comaShiftAtEdgePx * t;
    psf.comaDxPx = shift * dx / r;
    psf.comaDyPx = shift * dy / r;
  }
  return psf;
}

double SensorModel::worstBorderGrey(double magnitude) const {
  const int side = params_.onBoard.centroidWindowPx;
  const int half = side / 2;
  const double energy = signalElectrons(magnitude, params_.photometry.sensorBandLoNm,
                                        params_.photometry.sensorBandHiNm, params_.timing.exposure) /
                        electronsPerDn_;
  const auto window = analysis::PixelWindow::centred(0, 0, side);
  const auto onAxis = localPsf(params_.optics.principalXPx, params_.optics.principalYPx);
  std::array<double, kMaxWindowSide * kMaxWindowSide> grey{};
  const auto span = std::span<double>(grey.data(), static_cast<std::size_t>(window.pixelCount()));
  double worst = 0.0;
  // The star's centre over the central pixel in 0.05 px steps; only where that pixel is the
  // brightest (the window is centred on the brightest pixel).
  for (int iy = -10; iy <= 10; ++iy) {
    for (int ix = -10; ix <= 10; ++ix) {
      const analysis::Spot spot{0.05 * ix, 0.05 * iy, onAxis.coreSigmaPx, energy, onAxis.coreSigmaYPx};
      if (!analysis::renderSpot(spot, response_, window, span)) continue;
      const double centre = grey[static_cast<std::size_t>(half * side + half)];
      if (*std::max_element(span.begin(), span.end()) > centre) continue;
      for (int r = 0; r < side; ++r)
        for (int c = 0; c < side; ++c)
          if (r == 0 || c == 0 || r == side - 1 || c == side - 1)
            worst = std::max(worst, grey[static_cast<std::size_t>(r * side + c)]);
    }
  }
  return worst;
}

double SensorModel::signalElectrons(double magnitude, int bandLoNm, int bandHiNm,
                                    std::chrono::microseconds exposure) const {
  if (!finite(magnitude) || exposure.count() <= 0) return 0.0;
  const auto& ph = params_.photometry;
  const int lo = std::max(bandLoNm, ph.sensorBandLoNm);
  const int hi = std::min(bandHiNm, ph.sensorBandHiNm);
  if (hi <= lo) return 0.0;
  const double rateAtZeroMag = cumulativeRate_[static_cast<std::size_t>(hi - ph.sensorBandLoNm)] -
                               cumulativeRate_[static_cast<std::size_t>(lo - ph.sensorBandLoNm)];
  const double radiusM = params_.optics.apertureMm * 0.5e-3;
  const double areaM2 = std::numbers::pi * radiusM * radiusM;
  const double seconds = static_cast<double>(exposure.count()) * 1e-6;
  return std::pow(10.0, -0.4 * magnitude) * ph.zeroPointScale * rateAtZeroMag * areaM2 *
         params_.optics.transmission * seconds;
}

double SensorModel::signalElectrons(const StarLight& light, std::chrono::microseconds exposure) const {
  if (!light.lit) return 0.0;
  return signalElectrons(light.magnitude, light.bandLoNm, light.bandHiNm, exposure);
}

Result<analysis::ImagePoint> SensorModel::truePosition(const FrameAngles& angles) const {
  return geometry_.imagePoint(angles.outerDeg, angles.innerDeg);
}

namespace {

// A noise-free image is reused (and sub-instants merged) when the spot moved by at most this: the
// rendered spot then sits within 1e-6 px of the true one, a centroid within ~1.3e-6 px, over 3
// orders below the per-frame centroid noise (0.004 px) and the 20-sample mean's (0.0009 px;
// docs/simulated-sensor.md, "Numerical method and its bound"). The servo's settling wobble moves a
// still star by 3e-7 .. 1e-13 px from frame to frame, and each exact render of the lab preset costs
// ~80 us. (1e-9 px kept the lab preset's noise realisation of before; 1e-6 flips a few draws.)
constexpr double kRenderTolerancePx = 1e-6;
// A still star's light changes with it only through the vignetting, by far less than a real change
// of light (a new magnitude); a reused image is then within this of the light it stands for.
constexpr double kRenderEnergyTolerance = 1e-9;
constexpr std::size_t kMaxSources = 64 * 3;

bool withinRenderTolerance(double xPx, double yPx, double otherXPx, double otherYPx) noexcept {
  return std::abs(xPx - otherXPx) <= kRenderTolerancePx && std::abs(yPx - otherYPx) <= kRenderTolerancePx;
}

}  // namespace

Status SensorModel::renderClean(std::span<const Source> sources, std::size_t perInstant,
                                RenderedExposure& out) const {
  const auto& w = out.window;
  const auto count = static_cast<std::size_t>(w.pixelCount());
  // The noise-free image depends only on the window and the sources: a still star reuses it.
  const std::size_t keySize = 4 + 3 * sources.size();
  bool same = out.cacheKey.size() == keySize && out.cleanGrey.size() == count;
  const std::array<double, 4> windowKey{static_cast<double>(w.col0), static_cast<double>(w.row0),
                                        static_cast<double>(w.width), static_cast<double>(w.height)};
  for (std::size_t i = 0; same && i < 4; ++i) same = out.cacheKey[i] == windowKey[i];
  for (std::size_t i = 0; same && i < sources.size(); ++i) {
    const double energy = out.cacheKey[6 + 3 * i];
    same =
        withinRenderTolerance(out.cacheKey[4 + 3 * i], out.cacheKey[5 + 3 * i], sources[i].xPx,
                              sources[i].yPx) &&
        std::abs(energy - sources[i].energyGrey) <= kRenderEnergyTolerance * std::abs(sources[i].energyGrey);
  }
  // The key stays the rendered one, so a reused image is never further than the tolerance from
  // the sources it stands for, however many frames reuse it.
  if (same) return {};
  // Until this render has succeeded nothing of the last image may be reused: a failed render
  // leaves no key (the next exposure renders anew) and no pixels to draw.
  out.cacheKey.clear();
  out.candidates.clear();
  const auto keepKey = [&] {
    out.cacheKey.assign(windowKey.begin(), windowKey.end());
    for (const auto& src : sources) {
      out.cacheKey.push_back(src.xPx);
      out.cacheKey.push_back(src.yPx);
      out.cacheKey.push_back(src.energyGrey);
    }
  };

  const auto& map = params_.map;
  const bool mapped = map.any();
  const bool sameMapWindow = out.mapWindow.col0 == w.col0 && out.mapWindow.row0 == w.row0 &&
                             out.mapWindow.width == w.width && out.mapWindow.height == w.height &&
                             out.mapGain.size() == count;
  if (mapped && !sameMapWindow) {
    out.mapShape.resize(count);
    out.mapGain.resize(count);
    out.mapDarkGrey.resize(count);
    for (int r = 0; r < w.height; ++r) {
      for (int c = 0; c < w.width; ++c) {
        const auto k = static_cast<std::size_t>(r * w.width + c);
        const auto e = pixelMapEntry(map, mapSeed_, w.col0 + c, w.row0 + r);
        out.mapShape[k] = e.shape;
        out.mapGain[k] = e.gain;
        out.mapDarkGrey[k] = e.darkGrey;
      }
    }
    out.mapWindow = w;
  }

  out.cleanGrey.assign(count, 0.0);
  out.spots.clear();
  out.spotSupport.clear();
  out.spotGrey.resize(count);
  const bool lazy = map.geometric();
  const auto spotSpan = std::span<double>(out.spotGrey.data(), count);
  const auto renderOne = [&](const analysis::Spot& spot) -> Status {
    if (spot.energy <= 0.0) return {};
    if (lazy) {
      if (auto ok = analysis::validateSpot(spot); !ok)
        return fail(ok.error().code, "simulated sensor render: " + ok.error().message);
      out.spots.push_back(spot);
      out.spotSupport.push_back(analysis::perturbedSupport(spot, w));
      return {};
    }
    auto ok = analysis::renderSpot(spot, response_, w, spotSpan);
    if (!ok) return fail(ok.error().code, "simulated sensor render: " + ok.error().message);
    for (std::size_t p = 0; p < count; ++p) out.cleanGrey[p] += out.spotGrey[p];
    return {};
  };
  // A static star gives (nearly) identical sub-instants: each is rendered with the first of the
  // same spot (extra spot k of each sub-instant) within the tolerance, their light summed.
  std::array<std::size_t, kMaxSources> leader;  // only the entries of the sources are written and read
  for (std::size_t i = 0; i < sources.size(); ++i) {
    leader[i] = i;
    for (std::size_t j = i % perInstant; j < i; j += perInstant) {
      if (leader[j] == j &&
          withinRenderTolerance(sources[j].xPx, sources[j].yPx, sources[i].xPx, sources[i].yPx)) {
        leader[i] = j;
        break;
      }
    }
  }
  for (std::size_t i = 0; i < sources.size(); ++i) {
    if (leader[i] != i) continue;
    double energy = sources[i].energyGrey;
    for (std::size_t j = i + perInstant; j < sources.size(); j += perInstant) {
      if (leader[j] == i) energy += sources[j].energyGrey;
    }
    if (energy <= 0.0) continue;
    const auto psf = localPsf(sources[i].xPx, sources[i].yPx);
    const double coma = psf.comaWeight;
    if (auto ok = renderOne(
            {sources[i].xPx, sources[i].yPx, psf.coreSigmaPx, energy * (1.0 - coma), psf.coreSigmaYPx});
        !ok)
      return ok;
    if (coma > 0.0) {
      if (auto ok = renderOne(
              {sources[i].xPx + psf.comaDxPx, sources[i].yPx + psf.comaDyPx, psf.comaSigmaPx, energy * coma});
          !ok)
        return ok;
    }
  }
  out.shotNoise.resize(count);
  out.shotReady.assign(count, 0);
  out.candidates.clear();
  if (lazy) {
    out.cleanReady.assign(count, 0);
    integrateCandidates(out);
    keepKey();
    return {};
  }
  if (mapped) {
    for (std::size_t p = 0; p < count; ++p)
      out.cleanGrey[p] = out.cleanGrey[p] * out.mapGain[p] + out.mapDarkGrey[p];
  }
  out.cleanReady.assign(count, 1);
  for (std::size_t p = 0; p < count; ++p) {
    if (out.cleanGrey[p] >= thresholdReachFloorGrey_) out.candidates.push_back(static_cast<std::uint32_t>(p));
  }
  keepKey();
  return {};
}

void SensorModel::integratePixel(RenderedExposure& exposure, std::size_t k, int col, int row) const {
  if (exposure.cleanReady[k] != 0) return;
  // The same terms in the same order as a render of each spot over the window, summed.
  double light = 0.0;
  for (std::size_t i = 0; i < exposure.spots.size(); ++i) {
    const auto& box = exposure.spotSupport[i];
    if (col < box.col0 || col >= box.col0 + box.width || row < box.row0 || row >= box.row0 + box.height)
      continue;
    const auto& spot = exposure.spots[i];
    light += spot.energy * analysis::perturbedPixelShare(spot, response_, exposure.mapShape[k], col, row);
  }
  exposure.cleanGrey[k] = light * exposure.mapGain[k] + exposure.mapDarkGrey[k];
  exposure.cleanReady[k] = 1;
}

void SensorModel::integrateCandidates(RenderedExposure& exposure) const {
  const auto& w = exposure.window;
  const auto count = static_cast<std::size_t>(w.pixelCount());
  // A bound on each pixel's light: each rectangle of its sensitive area lies inside the nominal
  // rectangle grown by the map's largest shift and scaling, and the Gaussian's mass over that box
  // is separable (one factor a column and one a row), so the sum over the rectangles of those
  // masses is at least what the area collects. A pixel whose bound stays under the
  // threshold-reach floor cannot be a candidate; it is integrated only if it is realised.
  double reach = 0.0, grow = 0.0;
  for (const auto& p : exposure.mapShape) {
    reach = std::max({reach, std::abs(p.dxPx), std::abs(p.dyPx)});
    grow = std::max(grow, std::abs(p.scale));
  }
  // The tabulated erfc is within 1.2e-14 of the exact one, in the share as in the bound.
  constexpr double kTableSlack = 1e-12;
  const auto mass = [](double centre, double sigma, double lo, double hi) {
    const double scale = 0.70710678118654752440 / sigma;
    return 0.5 *
           (analysis::erfcTabulated((lo - centre) * scale) - analysis::erfcTabulated((hi - centre) * scale));
  };
  exposure.spotGrey.assign(count, 0.0);  // the bound, before the map's gain and offset
  for (std::size_t i = 0; i < exposure.spots.size(); ++i) {
    const auto& spot = exposure.spots[i];
    const auto& box = exposure.spotSupport[i];
    if (box.width <= 0 || box.height <= 0) continue;
    exposure.boundX.resize(static_cast<std::size_t>(box.width));
    exposure.boundY.resize(static_cast<std::size_t>(box.height));
    for (int j = 0; j < response_.rectCount(); ++j) {
      const auto& rect = response_.rects()[j];
      const double halfX = 0.5 * (rect.x1 - rect.x0) * (1.0 + grow) + reach;
      const double halfY = 0.5 * (rect.y1 - rect.y0) * (1.0 + grow) + reach;
      const double midX = 0.5 * (rect.x0 + rect.x1), midY = 0.5 * (rect.y0 + rect.y1);
      for (int c = 0; c < box.width; ++c) {
        const double centre = box.col0 + c + midX;
        exposure.boundX[static_cast<std::size_t>(c)] =
            mass(spot.x0Px, spot.sigmaPx, centre - halfX, centre + halfX);
      }
      for (int r = 0; r < box.height; ++r) {
        const double centre = box.row0 + r + midY;
        exposure.boundY[static_cast<std::size_t>(r)] =
            mass(spot.y0Px, spot.sigmaY(), centre - halfY, centre + halfY);
      }
      for (int r = 0; r < box.height; ++r) {
        const auto rowStart =
            static_cast<std::size_t>((box.row0 - w.row0 + r) * w.width + (box.col0 - w.col0));
        const double byRow = spot.energy * exposure.boundY[static_cast<std::size_t>(r)];
        for (int c = 0; c < box.width; ++c)
          exposure.spotGrey[rowStart + static_cast<std::size_t>(c)] +=
              byRow * exposure.boundX[static_cast<std::size_t>(c)] + spot.energy * kTableSlack;
      }
    }
  }
  for (std::size_t k = 0; k < count; ++k) {
    const double bound = exposure.spotGrey[k] * std::abs(exposure.mapGain[k]) + exposure.mapDarkGrey[k];
    if (bound < thresholdReachFloorGrey_) continue;
    integratePixel(exposure, k, w.col0 + static_cast<int>(k % static_cast<std::size_t>(w.width)),
                   w.row0 + static_cast<int>(k / static_cast<std::size_t>(w.width)));
    if (exposure.cleanGrey[k] >= thresholdReachFloorGrey_)
      exposure.candidates.push_back(static_cast<std::uint32_t>(k));
  }
}

namespace {

// The seed of one pixel's noise in one exposure: the exposure's key mixed with the pixel's place
// on the detector, so that a pixel's draw depends on nothing else (not the window, not which
// other pixels were drawn).
std::uint64_t pixelNoiseSeed(std::uint64_t exposureKey, int col, int row) noexcept {
  std::uint64_t place =
      (static_cast<std::uint64_t>(static_cast<std::uint32_t>(row)) << 32) | static_cast<std::uint32_t>(col);
  return exposureKey ^ analysis::splitmix64(place);
}

}  // namespace

void SensorModel::realisePixel(RenderedExposure& exposure, std::size_t k, int col, int row) const {
  if (exposure.realised[k] != 0) return;
  integratePixel(exposure, k, col, row);
  if (exposure.shotReady[k] == 0) {
    exposure.shotNoise[k] = analysis::PoissonMean(exposure.cleanGrey[k] * effects_.electronsPerGrey);
    exposure.shotReady[k] = 1;
  }
  analysis::Random random(pixelNoiseSeed(exposure.noiseKey, col, row));
  exposure.grey[k] = analysis::toGreyLevel(
      analysis::detectPixel(effects_, exposure.shotNoise[k], exposure.cleanGrey[k], random));
  exposure.realised[k] = 1;
}

void SensorModel::realise(RenderedExposure& exposure, const analysis::PixelWindow& region) const {
  const auto& w = exposure.window;
  if (exposure.grey.size() != static_cast<std::size_t>(w.pixelCount()) || w.pixelCount() <= 0) return;
  const int c0 = std::max(region.col0, w.col0), c1 = std::min(region.col0 + region.width, w.col0 + w.width);
  const int r0 = std::max(region.row0, w.row0), r1 = std::min(region.row0 + region.height, w.row0 + w.height);
  for (int r = r0; r < r1; ++r) {
    for (int c = c0; c < c1; ++c)
      realisePixel(exposure, static_cast<std::size_t>((r - w.row0) * w.width + (c - w.col0)), c, r);
  }
}

void SensorModel::realiseAll(RenderedExposure& exposure) const {
  realise(exposure, exposure.window);
}

Status SensorModel::renderExposure(std::span<const ExposureSample> samples,
                                   std::chrono::microseconds exposure, analysis::Random& random,
                                   RenderedExposure& out, std::span<const ExtraSpot> extra) const {
  out.window = analysis::PixelWindow{0, 0, 0, 0};
  out.grey.clear();
  out.starOnDetector = false;
  out.signalElectrons = 0.0;
  if (samples.empty()) return bad("renderExposure needs at least one truth sample");
  if (exposure.count() <= 0) return bad("renderExposure needs a positive exposure time");
  for (std::size_t i = 0; i < extra.size(); ++i) {
    const auto& e = extra[i];
    if (!(std::abs(e.dxPx) <= kMaxExtraSpotOffsetPx && std::abs(e.dyPx) <= kMaxExtraSpotOffsetPx) ||
        !finite(e.magnitude))
      return bad(fmt::format("extra spot {} offset ({}, {}) px must be within +-{} px, magnitude finite", i,
                             e.dxPx, e.dyPx, kMaxExtraSpotOffsetPx));
  }

  // Each sub-instant carries 1/n of the exposure's light, at where the optics put the star then.
  const double perSample = 1.0 / static_cast<double>(samples.size());
  std::array<Source, kMaxSources> sources;  // SensorModel::Source; only the first sourceCount are set
  std::size_t sourceCount = 0;
  const std::size_t perInstant = 1 + extra.size();
  const bool manySources = samples.size() * perInstant > sources.size();
  if (manySources) return bad("renderExposure: too many truth samples x extra spots (at most 192)");
  double sumW = 0.0, sumX = 0.0, sumY = 0.0;
  double minX = 1e300, maxX = -1e300, minY = 1e300, maxY = -1e300;
  // An exposure's sub-instants share their light (one magnitude) and, for a still star, their
  // place: the photometry is computed once for the same light, and the vignetting once for places
  // within the render tolerance (the image is rendered once for them too).
  const auto sameLight = [](const StarLight& a, const StarLight& b) {
    return a.lit == b.lit && a.magnitude == b.magnitude && a.bandLoNm == b.bandLoNm &&
           a.bandHiNm == b.bandHiNm;
  };
  const StarLight* lastLight = nullptr;
  double lastElectrons = 0.0;
  double lastIllumX = 0.0, lastIllumY = 0.0, lastIllumination = -1.0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    if (!finite(s.angles.outerDeg) || !finite(s.angles.innerDeg))
      return bad(fmt::format("truth sample {}: frame angles ({}, {}) deg are not finite", i,
                             s.angles.outerDeg, s.angles.innerDeg));
    if (s.light.lit && !finite(s.light.magnitude))
      return bad(fmt::format("truth sample {}: magnitude {} is not finite", i, s.light.magnitude));
    if (lastLight == nullptr || !sameLight(*lastLight, s.light)) {
      lastElectrons = signalElectrons(s.light, exposure);
      lastLight = &s.light;
    }
    const double electrons = lastElectrons * perSample;
    if (electrons <= 0.0) continue;
    auto p = truePosition(s.angles);
    if (!p) continue;  // far outside the field: no light reaches the detector
    const double energy = electrons / electronsPerDn_;
    // Vignetting takes light from the star before the pixels see it; the true position stays the
    // chief ray's.
    if (lastIllumination < 0.0 || !withinRenderTolerance(lastIllumX, lastIllumY, p->xPx, p->yPx)) {
      lastIllumination = localPsf(p->xPx, p->yPx).illumination;
      lastIllumX = p->xPx;
      lastIllumY = p->yPx;
    }
    sources[sourceCount++] = Source{p->xPx, p->yPx, energy * lastIllumination};
    out.signalElectrons += electrons;
    sumW += energy;
    sumX += energy * p->xPx;
    sumY += energy * p->yPx;
    minX = std::min(minX, p->xPx);
    maxX = std::max(maxX, p->xPx);
    minY = std::min(minY, p->yPx);
    maxY = std::max(maxY, p->yPx);
    for (const auto& e : extra) {
      const double ee = signalElectrons(e.magnitude, s.light.bandLoNm, s.light.bandHiNm, exposure) *
                        perSample / electronsPerDn_ * localPsf(p->xPx + e.dxPx, p->yPx + e.dyPx).illumination;
      sources[sourceCount++] = Source{p->xPx + e.dxPx, p->yPx + e.dyPx, ee};
      minX = std::min(minX, p->xPx + e.dxPx);
      maxX = std::max(maxX, p->xPx + e.dxPx);
      minY = std::min(minY, p->yPx + e.dyPx);
      maxY = std::max(maxY, p->yPx + e.dyPx);
    }
  }
  if (sumW <= 0.0) return {};  // unlit or out of the field: an image of background, no spot
  out.trueXPx = sumX / sumW;
  out.trueYPx = sumY / sumW;

  // The window covers the track plus a margin, capped around the mean position (a star streaking
  // further than that in one exposure is not what this model is for), and clipped to the detector.
  const int margin = params_.onBoard.renderMarginPx;
  const int half = kMaxRenderSidePx / 2;
  const double cx = out.trueXPx, cy = out.trueYPx;
  const auto clampD = [](double v, double lo, double hi) { return std::max(lo, std::min(hi, v)); };
  const double loXd = clampD(std::floor(minX + 0.5) - margin, std::floor(cx) - half, 1e9);
  const double hiXd = clampD(std::floor(maxX + 0.5) + margin, -1e9, std::floor(cx) + half - 1);
  const double loYd = clampD(std::floor(minY + 0.5) - margin, std::floor(cy) - half, 1e9);
  const double hiYd = clampD(std::floor(maxY + 0.5) + margin, -1e9, std::floor(cy) + half - 1);
  const double last = params_.optics.detectorPx - 1.0;
  const double col0 = std::max(0.0, loXd), col1 = std::min(last, hiXd);
  const double row0 = std::max(0.0, loYd), row1 = std::min(last, hiYd);
  if (col1 < col0 || row1 < row0) return {};  // entirely off the detector
  out.window = analysis::PixelWindow{static_cast<int>(col0), static_cast<int>(row0),
                                     static_cast<int>(col1 - col0) + 1, static_cast<int>(row1 - row0) + 1};
  out.starOnDetector =
      out.trueXPx >= -0.5 && out.trueXPx <= last + 0.5 && out.trueYPx >= -0.5 && out.trueYPx <= last + 0.5;

  const auto count = static_cast<std::size_t>(out.window.pixelCount());
  if (auto ok = renderClean(std::span<const Source>(sources.data(), sourceCount), perInstant, out); !ok)
    return ok;

  // The pixels the on-board rule can see are drawn now (those that may reach the threshold); a
  // test-mode window draws its own when it is sent.
  out.grey.assign(count, 0);
  out.realised.assign(count, 0);
  out.noiseKey = random.nextU64();
  const auto width = static_cast<std::uint32_t>(out.window.width);
  for (const auto k : out.candidates)
    realisePixel(out, k, out.window.col0 + static_cast<int>(k % width),
                 out.window.row0 + static_cast<int>(k / width));
  return {};
}

void SensorModel::centroidOnBoard(const RenderedExposure& exposure, OnBoardResult& out) const {
  out.spots.clear();
  out.truncated = false;
  const auto& w = exposure.window;
  if (w.width <= 0 || w.height <= 0 || exposure.grey.size() != static_cast<std::size_t>(w.pixelCount()))
    return;
  const double threshold = params_.onBoard.thresholdGrey;
  const auto at = [&](int c, int r) -> int {
    return exposure.grey[static_cast<std::size_t>(r * w.width + c)];
  };

  // Local maxima at or above the threshold. A plateau of equal pixels yields one maximum: a pixel
  // must beat its neighbours earlier in raster order and at least equal the later ones.
  struct Peak {
    int c, r, grey;
  };
  // Left uninitialised (a frame is hot): only the first peakCount are written and read.
  std::array<Peak, 256> peaks;
  std::size_t peakCount = 0;
  // Grey levels are integers: at or above the threshold is at or above its ceiling. Most of the
  // window is dark, so the scan first skips to the next pixel that is not.
  const auto lowestLit = static_cast<std::uint16_t>(std::clamp(std::ceil(threshold), 1.0, 65535.0));
  for (int r = 0; r < w.height && peakCount < peaks.size(); ++r) {
    const std::uint16_t* line = exposure.grey.data() + static_cast<std::size_t>(r * w.width);
    for (int c = 0; c < w.width && peakCount < peaks.size(); ++c) {
      if (line[c] < lowestLit) continue;
      const int g = line[c];
      bool isMax = true;
      for (int dr = -1; dr <= 1 && isMax; ++dr) {
        for (int dc = -1; dc <= 1; ++dc) {
          if (dr == 0 && dc == 0) continue;
          const int nc = c + dc, nr = r + dr;
          if (nc < 0 || nr < 0 || nc >= w.width || nr >= w.height) continue;
          const int n = at(nc, nr);
          const bool earlier = dr < 0 || (dr == 0 && dc < 0);
          if (earlier ? n >= g : n > g) {
            isMax = false;
            break;
          }
        }
      }
      if (isMax) peaks[peakCount++] = Peak{c, r, g};
    }
  }
  // Brightest first, equal peaks in raster order: an insertion sort, stable and without the
  // buffer std::stable_sort allocates (a frame holds one peak or a few).
  for (std::size_t i = 1; i < peakCount; ++i) {
    const Peak moving = peaks[i];
    std::size_t j = i;
    for (; j > 0 && peaks[j - 1].grey < moving.grey; --j) peaks[j] = peaks[j - 1];
    peaks[j] = moving;
  }

  // Maxima closer than the blend distance to a brighter accepted one are the same spot.
  std::array<std::size_t, 256> spotPeak;
  std::array<bool, 256> blended;
  std::size_t spotCount = 0;
  const double blend2 = params_.onBoard.blendDistancePx * params_.onBoard.blendDistancePx;
  for (std::size_t i = 0; i < peakCount; ++i) {
    bool merged = false;
    for (std::size_t s = 0; s < spotCount; ++s) {
      const double dc = peaks[i].c - peaks[spotPeak[s]].c;
      const double dr = peaks[i].r - peaks[spotPeak[s]].r;
      if (dc * dc + dr * dr < blend2) {
        blended[s] = true;
        merged = true;
        break;
      }
    }
    if (!merged) {
      spotPeak[spotCount] = i;
      blended[spotCount] = false;
      ++spotCount;
    }
  }

  const int half = params_.onBoard.centroidWindowPx / 2;
  std::array<std::uint16_t, kMaxWindowSide * kMaxWindowSide> box;
  for (std::size_t s = 0; s < spotCount; ++s) {
    if (out.spots.size() == static_cast<std::size_t>(kMaxStarsPerList)) {
      out.truncated = true;
      break;
    }
    const Peak& p = peaks[spotPeak[s]];
    // The centroid window, clipped to the rendered window (which is clipped to the detector).
    const int c0 = std::max(0, p.c - half), c1 = std::min(w.width - 1, p.c + half);
    const int r0 = std::max(0, p.r - half), r1 = std::min(w.height - 1, p.r + half);
    const int bw = c1 - c0 + 1, bh = r1 - r0 + 1;
    // Only the pixels that may reach the threshold are drawn (renderExposure): the others of the
    // window are below it but for a chance under kThresholdReachProbability, and below the
    // threshold a pixel takes no part in the centroid, the grey sum or the flags.
    bool saturated = false;
    // A window cut short (by the detector's border) touches its edge by definition.
    bool edge = (c1 - c0 != 2 * half) || (r1 - r0 != 2 * half);
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) {
        const int g = at(c, r);
        box[static_cast<std::size_t>((r - r0) * bw + (c - c0))] = static_cast<std::uint16_t>(g);
        if (g >= adcMaxDn_) saturated = true;
        const bool onRing = c == p.c - half || c == p.c + half || r == p.r - half || r == p.r + half;
        if (onRing && g >= threshold) edge = true;
      }
    }
    const int gc0 = w.col0 + c0, gr0 = w.row0 + r0;
    const analysis::ImageViewU16 view{
        gc0, gr0, bw, bh, std::span<const std::uint16_t>(box.data(), static_cast<std::size_t>(bw * bh))};
    const auto cog = analysis::centreOfGravity(view, {threshold, analysis::ThresholdConvention::Raw});
    if (!cog.usable()) continue;
    OnBoardSpot spot;
    spot.record.xPx = toQ16Grid(cog.xPx);
    spot.record.yPx = toQ16Grid(cog.yPx);
    spot.record.greySum = static_cast<std::uint32_t>(std::llround(cog.greySum));
    spot.record.peak = static_cast<std::uint16_t>(p.grey);
    spot.record.pixelCount = static_cast<std::uint8_t>(std::min(cog.pixelCount, 255));
    spot.record.flags = static_cast<std::uint8_t>((saturated ? star_flags::kSaturated : 0) |
                                                  (edge ? star_flags::kTouchesWindowEdge : 0) |
                                                  (blended[s] ? star_flags::kBlended : 0));
    spot.peakCol = w.col0 + p.c;
    spot.peakRow = w.row0 + p.r;
    out.spots.push_back(spot);
  }
}

void SensorModel::applyCentroidMode(const RenderedExposure& exposure, analysis::Random& random,
                                    OnBoardResult& out) const {
  const auto& b = params_.onBoard;
  if (b.centroidMode != CentroidMode::Truth || out.spots.empty()) return;
  // The star's own spot: a rendered centroid lies well inside its window around the truth, a
  // spurious star (offset by a configured amount) usually does not.
  const double reach = b.centroidWindowPx / 2 + 1.0;
  OnBoardSpot* star = nullptr;
  double best = reach * reach;
  for (auto& spot : out.spots) {
    const double dx = spot.record.xPx - exposure.trueXPx, dy = spot.record.yPx - exposure.trueYPx;
    if (dx * dx + dy * dy <= best) {
      best = dx * dx + dy * dy;
      star = &spot;
    }
  }
  if (star == nullptr) return;
  const double sigma = b.truthNoisePx;
  const double noiseX = sigma > 0.0 ? random.normal(0.0, sigma) : 0.0;
  const double noiseY = sigma > 0.0 ? random.normal(0.0, sigma) : 0.0;
  star->record.xPx = toQ16Grid(exposure.trueXPx + noiseX);
  star->record.yPx = toQ16Grid(exposure.trueYPx + noiseY);
}

double toQ16Grid(double valuePx) {
  return std::round(valuePx * 65536.0) / 65536.0;
}

}  // namespace sb::devices::sim
