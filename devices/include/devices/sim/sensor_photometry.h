#pragma once
// The simulated sensor's photometry as the Cramér-Rao bound takes it (analysis/random_error_bound.h):
// what the program hands acquisition's session records (acq::SensorPhotometryModel), so that
// acquisition itself needs no simulator code.

#include "analysis/random_error_bound.h"
#include "analysis/result.h"
#include "devices/sensor_sim_params.h"
#include "devices/star_simulator.h"

namespace sb::devices::sim {

// A star of `magnitude` (as the sensor sees it) in `band` over params.timing.exposure, on axis: its
// signal, electrons per grey level, temporal noise (background std with the extra read noise in
// quadrature), background level, PSF sigma, sensitive area, fill factor and centroid window, all
// from the parameters the simulated sensor renders with. Errors: what SensorModel::create and
// analysis::PhotometricParams::validate() refuse.
Result<analysis::PhotometricParams> onAxisPhotometry(const SensorSimParams& params, double magnitude,
                                                     const SpectralBand& band);

}  // namespace sb::devices::sim
