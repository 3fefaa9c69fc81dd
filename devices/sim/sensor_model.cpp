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

bool finite(double v) {
  return std::isfinite(v);
}

// Refusals name the field, so a wrong configuration says which value to fix.
Status bad(const std::string& what) {
  return fail(Errc::InvalidArgument, "simulated sensor: " + what);
}

}  // namespace

double SensorPhotometryParams::electronsPerDn() const {
  return fullWellE / std::ldexp(1.0, adcBits) / analogGain;
}

int SensorPhotometryParams::adcMaxDn() const {
  return (1 << adcBits) - 1;
}

std::chrono::nanoseconds SensorTimingParams::periodNs() const {
  return std::chrono::nanoseconds{static_cast<std::int64_t>(std::llround(1e9 / frameRateHz))};
}

SensorSimParams SensorSimParams::paperTable1() {
  SensorSimParams p;
  p.pixel.sigmaPx = 0.50;
  p.pixel.area = analysis::SensitiveArea::Right;
  p.pixel.fillFactor = 0.80;
  return p;
}

Status SensorSimParams::validate() const {
  const auto& o = optics;
  if (!(o.fieldOfViewDeg > 0.0 && o.fieldOfViewDeg < 120.0))
    return bad(fmt::format("optics.fieldOfViewDeg {} is outside (0, 120)", o.fieldOfViewDeg));
  if (o.detectorPx < 16 || o.detectorPx > 4096)
    return bad(fmt::format("optics.detectorPx {} is outside 16 .. 4096", o.detectorPx));
  if (!(o.pixelPitchUm > 0.0 && finite(o.pixelPitchUm)))
    return bad(fmt::format("optics.pixelPitchUm {} must be > 0", o.pixelPitchUm));
  if (!(o.principalXPx >= 0.0 && o.principalXPx <= o.detectorPx - 1.0 && o.principalYPx >= 0.0 &&
        o.principalYPx <= o.detectorPx - 1.0))
    return bad(
        fmt::format("optics principal point ({}, {}) is off the detector", o.principalXPx, o.principalYPx));
  if (!(o.apertureMm > 0.0 && finite(o.apertureMm)))
    return bad(fmt::format("optics.apertureMm {} must be > 0", o.apertureMm));
  if (!(o.transmission > 0.0 && o.transmission <= 1.0))
    return bad(fmt::format("optics.transmission {} is outside (0, 1]", o.transmission));
  if (!(pixel.sigmaPx >= 0.05 && pixel.sigmaPx <= 5.0))
    return bad(fmt::format("pixel.sigmaPx {} is outside 0.05 .. 5", pixel.sigmaPx));
  const auto& ph = photometry;
  if (ph.sensorBandLoNm < 300 || ph.sensorBandHiNm > 1200 || ph.sensorBandLoNm >= ph.sensorBandHiNm)
    return bad(fmt::format("photometry band {} .. {} nm must satisfy 300 <= lo < hi <= 1200",
                           ph.sensorBandLoNm, ph.sensorBandHiNm));
  if (!(ph.qeAtLo >= 0.0 && ph.qeAtLo <= 1.0 && ph.qeAtHi >= 0.0 && ph.qeAtHi <= 1.0))
    return bad(fmt::format("photometry QE {} .. {} is outside [0, 1]", ph.qeAtLo, ph.qeAtHi));
  if (!(ph.zeroPointScale > 0.0 && finite(ph.zeroPointScale)))
    return bad(fmt::format("photometry.zeroPointScale {} must be > 0", ph.zeroPointScale));
  if (!(ph.analogGain > 0.0 && finite(ph.analogGain)))
    return bad(fmt::format("photometry.analogGain {} must be > 0", ph.analogGain));
  if (!(ph.fullWellE >= 1.0 && finite(ph.fullWellE)))
    return bad(fmt::format("photometry.fullWellE {} must be >= 1", ph.fullWellE));
  if (ph.adcBits < 1 || ph.adcBits > 16)
    return bad(fmt::format("photometry.adcBits {} is outside 1 .. 16", ph.adcBits));
  if (!(ph.electronsPerDn() > 0.0 && finite(ph.electronsPerDn())))
    return bad("photometry gives a non-positive electrons per DN");
  const auto& n = noise;
  if (!(n.backgroundMeanGrey >= 0.0 && finite(n.backgroundMeanGrey)))
    return bad(fmt::format("noise.backgroundMeanGrey {} must be >= 0", n.backgroundMeanGrey));
  if (!(n.backgroundStdGrey >= 0.0 && finite(n.backgroundStdGrey)))
    return bad(fmt::format("noise.backgroundStdGrey {} must be >= 0", n.backgroundStdGrey));
  if (!(n.readNoiseE >= 0.0 && finite(n.readNoiseE)))
    return bad(fmt::format("noise.readNoiseE {} must be >= 0", n.readNoiseE));
  const auto& b = onBoard;
  if (!(b.thresholdGrey > 0.0 && finite(b.thresholdGrey)))
    return bad(fmt::format("onBoard.thresholdGrey {} must be > 0", b.thresholdGrey));
  if (b.centroidWindowPx < 1 || b.centroidWindowPx > kMaxWindowSide || b.centroidWindowPx % 2 == 0)
    return bad(
        fmt::format("onBoard.centroidWindowPx {} must be odd, 1 .. {}", b.centroidWindowPx, kMaxWindowSide));
  if (!(b.blendDistancePx >= 0.0 && b.blendDistancePx <= 20.0))
    return bad(fmt::format("onBoard.blendDistancePx {} is outside 0 .. 20", b.blendDistancePx));
  if (b.renderMarginPx < b.centroidWindowPx / 2 + 1 || b.renderMarginPx > 20)
    return bad(fmt::format("onBoard.renderMarginPx {} is outside {} .. 20", b.renderMarginPx,
                           b.centroidWindowPx / 2 + 1));
  if (b.subInstants < 1 || b.subInstants > 64)
    return bad(fmt::format("onBoard.subInstants {} is outside 1 .. 64", b.subInstants));
  const auto& t = timing;
  if (!(t.frameRateHz >= 1.0 && t.frameRateHz <= 50.0))
    return bad(fmt::format("timing.frameRateHz {} is outside 1 .. 50", t.frameRateHz));
  if (t.exposure.count() <= 0 || std::chrono::nanoseconds{t.exposure} > t.periodNs())
    return bad(fmt::format("timing.exposure {} us must be > 0 and <= the frame period {} us",
                           t.exposure.count(), t.periodNs().count() / 1000));
  if (!(std::abs(t.clockDriftPpm) <= 100.0))
    return bad(fmt::format("timing.clockDriftPpm {} is outside -100 .. 100", t.clockDriftPpm));
  if (t.powerUpOffset.count() < 0) return bad("timing.powerUpOffset must be >= 0");
  if (t.outputLatency.count() < 0 || t.outputJitterMax.count() < 0 ||
      t.outputLatency + t.outputJitterMax > std::chrono::milliseconds{5})
    return bad("timing.outputLatency + outputJitterMax must be >= 0 and <= 5 ms (the ICD's bound)");
  return {};
}

SensorModel::SensorModel(const SensorSimParams& params, analysis::BenchGeometry geometry,
                         analysis::PixelResponse response)
    : params_(params), geometry_(std::move(geometry)), response_(response) {
  electronsPerDn_ = params_.photometry.electronsPerDn();
  adcMaxDn_ = params_.photometry.adcMaxDn();
  const double readGrey = params_.noise.readNoiseE / electronsPerDn_;
  noiseStdGrey_ = std::hypot(params_.noise.backgroundStdGrey, readGrey);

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
  auto focal = analysis::focalLengthPx(o.fieldOfViewDeg, o.detectorPx);
  if (!focal) return fail(Errc::InvalidArgument, "simulated sensor: " + focal.error().message);
  analysis::BenchGeometryParams g;
  g.focalPx = *focal;
  g.principalXPx = o.principalXPx;
  g.principalYPx = o.principalYPx;
  g.signX = o.signX;
  g.signY = o.signY;
  g.mountXDeg = o.mountXDeg;
  g.mountYDeg = o.mountYDeg;
  g.mountZDeg = o.mountZDeg;
  g.collimatorAzimuthDeg = o.collimatorAzimuthDeg;
  g.collimatorElevationDeg = o.collimatorElevationDeg;
  g.distortion = analysis::RadialDistortion{o.distortionK1, o.distortionK2};
  g.widthPx = o.detectorPx;
  g.heightPx = o.detectorPx;
  auto geometry = analysis::BenchGeometry::create(g);
  if (!geometry) return fail(Errc::InvalidArgument, "simulated sensor optics: " + geometry.error().message);
  auto response = analysis::PixelResponse::make(params.pixel.area, params.pixel.fillFactor);
  if (!response) return fail(Errc::InvalidArgument, "simulated sensor pixel: " + response.error().message);
  return SensorModel(params, std::move(*geometry), *response);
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
struct Source {
  double xPx;
  double yPx;
  double energyGrey;
};
}  // namespace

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
  std::array<Source, 64 * 3> sources{};
  std::size_t sourceCount = 0;
  const std::size_t perInstant = 1 + extra.size();
  const bool manySources = samples.size() * perInstant > sources.size();
  if (manySources) return bad("renderExposure: too many truth samples x extra spots (at most 192)");
  double sumW = 0.0, sumX = 0.0, sumY = 0.0;
  double minX = 1e300, maxX = -1e300, minY = 1e300, maxY = -1e300;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const auto& s = samples[i];
    if (!finite(s.angles.outerDeg) || !finite(s.angles.innerDeg))
      return bad(fmt::format("truth sample {}: frame angles ({}, {}) deg are not finite", i,
                             s.angles.outerDeg, s.angles.innerDeg));
    if (s.light.lit && !finite(s.light.magnitude))
      return bad(fmt::format("truth sample {}: magnitude {} is not finite", i, s.light.magnitude));
    const double electrons = signalElectrons(s.light, exposure) * perSample;
    if (electrons <= 0.0) continue;
    auto p = truePosition(s.angles);
    if (!p) continue;  // far outside the field: no light reaches the detector
    const double energy = electrons / electronsPerDn_;
    sources[sourceCount++] = Source{p->xPx, p->yPx, energy};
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
                        perSample / electronsPerDn_;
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
  out.meanGrey.assign(count, 0.0);
  out.spotGrey.resize(count);
  const auto spotSpan = std::span<double>(out.spotGrey.data(), count);
  for (std::size_t i = 0; i < sourceCount; ++i) {
    // A static star gives identical sub-instants: render them once with their summed light.
    double energy = sources[i].energyGrey;
    const std::size_t k = i % perInstant;
    bool repeated = false;
    for (std::size_t j = k; j < i; j += perInstant) {
      if (sources[j].xPx == sources[i].xPx && sources[j].yPx == sources[i].yPx) {
        repeated = true;
        break;
      }
    }
    if (repeated) continue;
    for (std::size_t j = i + perInstant; j < sourceCount; j += perInstant) {
      if (sources[j].xPx == sources[i].xPx && sources[j].yPx == sources[i].yPx)
        energy += sources[j].energyGrey;
    }
    if (energy <= 0.0) continue;
    const analysis::Spot spot{sources[i].xPx, sources[i].yPx, params_.pixel.sigmaPx, energy};
    if (auto ok = analysis::renderSpot(spot, response_, out.window, spotSpan); !ok)
      return fail(ok.error().code, "simulated sensor render: " + ok.error().message);
    for (std::size_t p = 0; p < count; ++p) out.meanGrey[p] += out.spotGrey[p];
  }

  analysis::DetectorEffects effects;
  effects.electronsPerGrey = params_.noise.shotNoise ? electronsPerDn_ : 0.0;
  effects.backgroundGrey = params_.noise.backgroundMeanGrey;
  effects.noiseStdGrey = noiseStdGrey_;
  effects.fullWellGrey =
      std::min(params_.photometry.fullWellE / electronsPerDn_, static_cast<double>(adcMaxDn_));
  effects.quantise = true;
  const auto meanSpan = std::span<double>(out.meanGrey.data(), count);
  if (auto ok = analysis::applyDetector(effects, random, meanSpan); !ok)
    return fail(ok.error().code, "simulated sensor detector: " + ok.error().message);
  out.grey.resize(count);
  if (auto ok = analysis::toGreyLevels(meanSpan, out.grey); !ok)
    return fail(ok.error().code, "simulated sensor ADC: " + ok.error().message);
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
  std::array<Peak, 256> peaks{};
  std::size_t peakCount = 0;
  for (int r = 0; r < w.height && peakCount < peaks.size(); ++r) {
    for (int c = 0; c < w.width && peakCount < peaks.size(); ++c) {
      const int g = at(c, r);
      if (g < threshold) continue;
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
  std::stable_sort(peaks.begin(), peaks.begin() + static_cast<std::ptrdiff_t>(peakCount),
                   [](const Peak& a, const Peak& b) { return a.grey > b.grey; });

  // Maxima closer than the blend distance to a brighter accepted one are the same spot.
  std::array<std::size_t, 256> spotPeak{};
  std::array<bool, 256> blended{};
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
  std::array<std::uint16_t, kMaxWindowSide * kMaxWindowSide> box{};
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

double toQ16Grid(double valuePx) {
  return std::round(valuePx * 65536.0) / 65536.0;
}

}  // namespace sb::devices::sim
