// Quick direct study of the lab preset (no link, no turntable errors): the Table 2 rows, the y
// centre scan and the random error, for a few seeds, with parameter overrides for tuning:
//   study_lab_sensor_direct [seeds=N] [first=S] [key=value ...]
// keys: sigma, aspect, ff, scatter, ffscatter, prnu, dsnu, cos, vig, grow, comaw, comas, comasig, roll,
// noise, hot, hotgrey, sx, sy, px, py, mirror, astig0, astige, zp (zero point), ideal
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>

#include "devices/sim/sensor_model.h"
#include "support/lab_scan.h"

using namespace sb;
using namespace sb::devices::sim;

int main(int argc, char** argv) {
  std::map<std::string, double> kv;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    const auto eq = a.find('=');
    if (eq == std::string::npos) continue;
    kv[a.substr(0, eq)] = std::atof(a.substr(eq + 1).c_str());
  }
  const auto get = [&](const char* k, double d) { return kv.count(k) ? kv[k] : d; };
  const int seeds = static_cast<int>(get("seeds", 3));
  const int first = static_cast<int>(get("first", 1));
  const bool randomErr = get("random", 1) != 0;
  auto p = SensorSimParams::lab();
  p.pixel.sigmaPx = get("sigma", p.pixel.sigmaPx);
  p.pixel.lShapeAspect = get("aspect", p.pixel.lShapeAspect);
  p.pixel.fillFactor = get("ff", p.pixel.fillFactor);
  p.map.centreScatterPx = get("scatter", p.map.centreScatterPx);
  p.map.fillFactorScatter = get("ffscatter", p.map.fillFactorScatter);
  p.map.prnu = get("prnu", p.map.prnu);
  p.map.dsnuGrey = get("dsnu", p.map.dsnuGrey);
  p.field.illuminationCosPower = get("cos", p.field.illuminationCosPower);
  p.field.vignettingAtEdge = get("vig", p.field.vignettingAtEdge);
  p.field.sigmaGrowthAtEdge = get("grow", p.field.sigmaGrowthAtEdge);
  p.field.comaWeightAtEdge = get("comaw", p.field.comaWeightAtEdge);
  p.field.comaShiftAtEdgePx = get("comas", p.field.comaShiftAtEdgePx);
  p.field.comaSigmaPx = get("comasig", p.field.comaSigmaPx);
  p.optics.mountZDeg = get("roll", p.optics.mountZDeg);
  p.noise.backgroundStdGrey = get("noise", p.noise.backgroundStdGrey);
  p.map.hotPixelFraction = get("hot", p.map.hotPixelFraction);
  p.map.sharedOffsetXPx = get("sx", p.map.sharedOffsetXPx);
  p.map.sharedOffsetYPx = get("sy", p.map.sharedOffsetYPx);
  p.optics.principalXPx = get("px", p.optics.principalXPx);
  p.optics.principalYPx = get("py", p.optics.principalYPx);
  p.map.hotPixelGrey = get("hotgrey", p.map.hotPixelGrey);
  p.pixel.mirrorY = get("mirror", p.pixel.mirrorY ? 1 : 0) != 0;
  p.field.astigmatismOnAxis = get("astig0", p.field.astigmatismOnAxis);
  p.field.astigmatismAtEdge = get("astige", p.field.astigmatismAtEdge);
  p.photometry.zeroPointScale = get("zp", p.photometry.zeroPointScale);
  if (kv.count("ideal")) p = SensorSimParams::ideal();
  const double fields[] = {0.0, 0.5, 2.0, 4.0, 6.0, 8.0};
  double sumB[6] = {}, sumA[6] = {}, sumY = 0, sumYa = 0, sumRx = 0, sumRy = 0;
  for (int s = first; s < first + seeds; ++s) {
    p.seed = static_cast<std::uint64_t>(s) * 7919 + 11;
    auto model = SensorModel::create(p);
    if (!model) {
      std::printf("%s\n", model.error().describe().c_str());
      return 2;
    }
    analysis::Random random(static_cast<std::uint64_t>(s));
    const auto centre = testing::labScan(*model, random, 0.0, 0.0, analysis::ScanAxis::Outer);
    const auto cm = testing::centreModel(centre.extraction);
    std::printf("seed %d:", s);
    for (int f = 0; f < 6; ++f) {
      const auto scan =
          f == 0 ? centre : testing::labScan(*model, random, fields[f], 0.0, analysis::ScanAxis::Outer);
      const double before = scan.extraction.errorStdPx, after = testing::stdAfter(scan.extraction, cm);
      sumB[f] += before;
      sumA[f] += after;
      std::printf(" %.1f: %.4f/%.4f", fields[f], before, after);
    }
    const auto y = testing::labScan(*model, random, 0.0, 0.0, analysis::ScanAxis::Inner);
    const double ya = testing::stdAfter(y.extraction, testing::centreModel(y.extraction));
    sumY += y.extraction.errorStdPx;
    sumYa += ya;
    const auto fy = analysis::fitScurve(y.extraction).value();
    const auto fx = analysis::fitScurve(centre.extraction).value();
    std::printf(" | y %.4f/%.4f | A x %.4f phi %.2f, y %.4f phi %.2f", y.extraction.errorStdPx, ya,
                fx.sine.model.amplitudePx, fx.sine.model.phaseRad, fy.sine.model.amplitudePx,
                fy.sine.model.phaseRad);
    if (randomErr) {
      double rx = 0, ry = 0;
      for (int k = 0; k < 100; ++k) {
        const double o = random.uniform(-9.0, 9.0), in = random.uniform(-9.0, 9.0);
        const auto r = testing::labScan(*model, random, o, in, analysis::ScanAxis::Outer, 2, 20);
        rx += r.randomErrorPx;
        ry += r.randomErrorOtherPx;
      }
      sumRx += rx / 100;
      sumRy += ry / 100;
      std::printf(" | rnd %.4f %.4f", rx / 100, ry / 100);
    }
    std::printf("\n");
  }
  std::printf("mean:");
  for (int f = 0; f < 6; ++f)
    std::printf(" %.1f: %.4f/%.4f (%.0f%%)", fields[f], sumB[f] / seeds, sumA[f] / seeds,
                100 * (1 - sumA[f] / sumB[f]));
  std::printf(" | y %.4f/%.4f | rnd %.4f %.4f\n", sumY / seeds, sumYa / seeds, sumRx / seeds, sumRy / seeds);
  std::printf(
      "paper: 0.0: 0.048/0.027 0.5: 0.047/0.027 2.0: 0.048/0.028 4.0: 0.048/0.029 6.0: 0.050/0.031 8.0: "
      "0.056/0.036 rnd 0.0036\n");
  return 0;
}
