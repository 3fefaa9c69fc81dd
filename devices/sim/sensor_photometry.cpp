#include "devices/sim/sensor_photometry.h"

#include <cmath>

#include "devices/sim/sensor_model.h"

namespace sb::devices::sim {

Result<analysis::PhotometricParams> onAxisPhotometry(const SensorSimParams& params, double magnitude,
                                                     const SpectralBand& band) {
  auto model = SensorModel::create(params);
  if (!model) return tl::unexpected(model.error());
  const SensorSimParams& p = model->params();
  const double electronsPerGrey = model->electronsPerDn();
  const double signalElectrons = model->signalElectrons(magnitude, band.loNm, band.hiNm, p.timing.exposure);
  const double readNoiseGrey = std::hypot(p.noise.backgroundStdGrey, p.noise.readNoiseE / electronsPerGrey);
  analysis::PhotometricParams photometry =
      analysis::PhotometricParams::fromGrey(signalElectrons / electronsPerGrey, electronsPerGrey,
                                            readNoiseGrey, p.noise.backgroundMeanGrey, p.pixel.sigmaPx);
  photometry.area = p.pixel.area;
  photometry.fillFactor = p.pixel.fillFactor;
  photometry.windowSidePx = p.onBoard.centroidWindowPx;
  if (auto valid = photometry.validate(); !valid) return tl::unexpected(valid.error());
  return photometry;
}

}  // namespace sb::devices::sim
