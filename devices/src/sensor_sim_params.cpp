#include "devices/sensor_sim_params.h"

#include <fmt/format.h>

#include <cmath>
#include <string>

#include "devices/sensor_frames.h"

namespace sb::devices::sim {
namespace {

// The lab preset's tuned values (docs/simulated-sensor.md says how each was chosen).
constexpr double kLabSigmaPx = 0.325;
constexpr double kLabLShapeAspect = 1.0;
constexpr double kLabCentreScatterPx = 0.0;
constexpr double kLabSharedOffsetXPx = 0.04;
constexpr double kLabSharedOffsetYPx = 0.02;
constexpr double kLabPrincipalXPx = 512.1;
constexpr double kLabPrincipalYPx = 511.8;
constexpr double kLabVignettingAtEdge = 0.0;
constexpr double kLabSigmaGrowthAtEdge = -0.12;
constexpr double kLabFocalPlaneTiltAtEdge = -0.05;
constexpr double kLabComaWeightAtEdge = 0.25;
constexpr double kLabComaShiftAtEdgePx = 0.15;
constexpr double kLabComaSigmaPx = 0.40;
constexpr double kLabAstigmatismAtEdge = -0.3;
constexpr double kLabMountRollDeg = -0.04;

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

std::string_view toString(SensorPreset preset) noexcept {
  return preset == SensorPreset::Lab ? "lab" : "ideal";
}

Result<SensorPreset> parseSensorPreset(std::string_view text) {
  if (text == "lab") return SensorPreset::Lab;
  if (text == "ideal") return SensorPreset::Ideal;
  return fail(Errc::InvalidArgument,
              "sensor preset must be \"lab\" or \"ideal\", got '" + std::string(text) + "'");
}

std::string_view toString(CentroidMode mode) noexcept {
  return mode == CentroidMode::Truth ? "truth" : "rendered";
}

Result<CentroidMode> parseCentroidMode(std::string_view text) {
  if (text == "rendered") return CentroidMode::Rendered;
  if (text == "truth") return CentroidMode::Truth;
  return fail(Errc::InvalidArgument,
              "centroid mode must be \"rendered\" or \"truth\", got '" + std::string(text) + "'");
}

SensorSimParams SensorSimParams::lab() {
  // Values and their sources: docs/simulated-sensor.md, "The lab preset".
  SensorSimParams p;
  p.pixel.sigmaPx = kLabSigmaPx;
  p.pixel.area = analysis::SensitiveArea::LShape;
  p.pixel.fillFactor = 0.80;
  p.pixel.lShapeAspect = kLabLShapeAspect;
  p.pixel.mirrorY = true;
  p.map.centreScatterPx = kLabCentreScatterPx;
  p.map.sharedOffsetXPx = kLabSharedOffsetXPx;
  p.map.sharedOffsetYPx = kLabSharedOffsetYPx;
  p.map.fillFactorScatter = 0.02;
  p.map.prnu = 0.01;
  p.map.dsnuGrey = 0.06;
  p.map.hotPixelFraction = 1e-4;
  p.map.hotPixelGrey = 0.8;
  p.noise.backgroundStdGrey = 0.19;  // temporal; with the 0.06 grey DSNU the image's std stays 0.20
  p.field.illuminationCosPower = 4.0;
  p.field.vignettingAtEdge = kLabVignettingAtEdge;
  p.field.sigmaGrowthAtEdge = kLabSigmaGrowthAtEdge;
  p.field.comaWeightAtEdge = kLabComaWeightAtEdge;
  p.field.comaShiftAtEdgePx = kLabComaShiftAtEdgePx;
  p.field.comaSigmaPx = kLabComaSigmaPx;
  p.field.astigmatismAtEdge = kLabAstigmatismAtEdge;
  p.field.focalPlaneTiltAtEdge = kLabFocalPlaneTiltAtEdge;
  p.optics.mountZDeg = kLabMountRollDeg;
  p.optics.principalXPx = kLabPrincipalXPx;
  p.optics.principalYPx = kLabPrincipalYPx;
  return p;
}

SensorSimParams SensorSimParams::preset(SensorPreset which) {
  return which == SensorPreset::Lab ? lab() : ideal();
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
  if (!(pixel.lShapeAspect >= 0.1 && pixel.lShapeAspect <= 10.0))
    return bad(fmt::format("pixel.lShapeAspect {} is outside 0.1 .. 10", pixel.lShapeAspect));
  const auto& m = map;
  if (!(m.centreScatterPx >= 0.0 && m.centreScatterPx <= 0.1))
    return bad(fmt::format("map.centreScatterPx {} is outside 0 .. 0.1 px", m.centreScatterPx));
  if (!(std::abs(m.sharedOffsetXPx) <= 0.1 && std::abs(m.sharedOffsetYPx) <= 0.1))
    return bad(fmt::format("map shared-layout offsets ({}, {}) px are outside -0.1 .. 0.1", m.sharedOffsetXPx,
                           m.sharedOffsetYPx));
  if (!(m.fillFactorScatter >= 0.0 && m.fillFactorScatter <= 0.05))
    return bad(fmt::format("map.fillFactorScatter {} is outside 0 .. 0.05", m.fillFactorScatter));
  if (!(m.prnu >= 0.0 && m.prnu <= 0.2)) return bad(fmt::format("map.prnu {} is outside 0 .. 0.2", m.prnu));
  if (!(m.dsnuGrey >= 0.0 && m.dsnuGrey <= 10.0))
    return bad(fmt::format("map.dsnuGrey {} is outside 0 .. 10 grey", m.dsnuGrey));
  if (!(m.hotPixelFraction >= 0.0 && m.hotPixelFraction <= 0.01))
    return bad(fmt::format("map.hotPixelFraction {} is outside 0 .. 0.01", m.hotPixelFraction));
  if (!(m.hotPixelGrey >= 0.0 && m.hotPixelGrey <= 1000.0))
    return bad(fmt::format("map.hotPixelGrey {} is outside 0 .. 1000 grey", m.hotPixelGrey));
  const auto& f = field;
  if (!(f.illuminationCosPower >= 0.0 && f.illuminationCosPower <= 8.0))
    return bad(fmt::format("field.illuminationCosPower {} is outside 0 .. 8", f.illuminationCosPower));
  if (!(f.vignettingAtEdge >= 0.0 && f.vignettingAtEdge < 1.0))
    return bad(fmt::format("field.vignettingAtEdge {} is outside [0, 1)", f.vignettingAtEdge));
  if (!(f.sigmaGrowthAtEdge >= -0.5 && f.sigmaGrowthAtEdge <= 5.0))
    return bad(fmt::format("field.sigmaGrowthAtEdge {} is outside -0.5 .. 5", f.sigmaGrowthAtEdge));
  if (!(f.comaWeightAtEdge >= 0.0 && f.comaWeightAtEdge <= 0.5))
    return bad(fmt::format("field.comaWeightAtEdge {} is outside 0 .. 0.5", f.comaWeightAtEdge));
  if (!(std::abs(f.comaShiftAtEdgePx) <= 3.0))
    return bad(fmt::format("field.comaShiftAtEdgePx {} is outside -3 .. 3 px", f.comaShiftAtEdgePx));
  if (!(f.comaSigmaPx >= 0.05 && f.comaSigmaPx <= 5.0))
    return bad(fmt::format("field.comaSigmaPx {} is outside 0.05 .. 5 px", f.comaSigmaPx));
  if (!(std::abs(f.focalPlaneTiltAtEdge) <= 0.5))
    return bad(fmt::format("field.focalPlaneTiltAtEdge {} is outside -0.5 .. 0.5", f.focalPlaneTiltAtEdge));
  if (!(std::abs(f.astigmatismOnAxis) <= 0.4 && std::abs(f.astigmatismAtEdge) <= 0.4))
    return bad(fmt::format("field astigmatism on axis {} / at the edge {} is outside -0.4 .. 0.4",
                           f.astigmatismOnAxis, f.astigmatismAtEdge));
  if (onBoard.designMagnitude && !(*onBoard.designMagnitude >= -2.0 && *onBoard.designMagnitude <= 12.0))
    return bad(fmt::format("onBoard.designMagnitude {} is outside -2 .. 12", *onBoard.designMagnitude));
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
  if (!(b.truthNoisePx >= 0.0 && b.truthNoisePx <= 1.0))
    return bad(fmt::format("onBoard.truthNoisePx {} is outside 0 .. 1 px", b.truthNoisePx));
  if (b.centroidMode == CentroidMode::Rendered && b.truthNoisePx != 0.0)
    return bad(
        fmt::format("onBoard.truthNoisePx {} applies only to the truth centroid mode", b.truthNoisePx));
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

}  // namespace sb::devices::sim
