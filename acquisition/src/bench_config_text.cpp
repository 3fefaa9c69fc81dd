#include "acquisition/bench_config_text.h"

#include <fmt/format.h>

#include <cstdio>
#include <string_view>

namespace sb::acq {
namespace {

// Builds the text table by table; numbers in their shortest round-trip form.
class TomlWriter {
 public:
  void table(std::string_view name) {
    if (!out_.empty()) out_ += '\n';
    out_ += fmt::format("[{}]\n", name);
  }
  void number(std::string_view key, double value) {
    // fmt's "{}" is the shortest text that reads back to the same double ("0.333", "1e-05", "20").
    out_ += fmt::format("{} = {}\n", key, value);
  }
  void integer(std::string_view key, long long value) { out_ += fmt::format("{} = {}\n", key, value); }
  void ms(std::string_view key, std::chrono::milliseconds value) { integer(key, value.count()); }
  void boolean(std::string_view key, bool value) {
    out_ += fmt::format("{} = {}\n", key, value ? "true" : "false");
  }
  void string(std::string_view key, std::string_view value) {
    out_ += fmt::format("{} = {}\n", key, quoted(value));
  }
  template <class T>
  void list(std::string_view key, const std::vector<T>& values) {
    std::string text;
    for (const auto& v : values) {
      if (!text.empty()) text += ", ";
      text += item(v);
    }
    out_ += fmt::format("{} = [{}]\n", key, text);
  }
  std::string take() { return std::move(out_); }

 private:
  static std::string item(std::uint64_t v) { return std::to_string(v); }
  static std::string item(std::chrono::milliseconds v) { return std::to_string(v.count()); }
  static std::string item(const TimedLinkDrop& d) {
    return fmt::format("[{}, {}]", d.at.count(), d.duration.count());
  }
  static std::string item(const TimeWindow& w) {
    return fmt::format("[{}, {}]", w.from.count(), w.to.count());
  }

  // A TOML basic string: quotes, backslashes and control characters escaped.
  static std::string quoted(std::string_view text) {
    std::string out = "\"";
    for (const char c : text) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        out += '\\';
        out += c;
      } else if (u < 0x20 || u == 0x7f) {
        out += fmt::format("\\u{:04X}", u);
      } else {
        out += c;
      }
    }
    return out + "\"";
  }

  std::string out_;
};

void writeLink(TomlWriter& w, const LinkConfig& link) {
  w.string("kind", toString(link.kind));
  w.ms("connect_timeout_ms", link.connectTimeout);
  w.boolean("trace", link.trace);
  switch (link.kind) {
    case LinkKind::Sim:
      w.string("transport", toString(link.simTransport));
      if (link.simTransport == SimTransport::Tcp) w.integer("port", link.tcp.port);
      if (link.simTransport == SimTransport::Pty) w.string("pty_link", link.ptyLink);
      break;
    case LinkKind::Serial:
      w.string("path", link.serial.path);
      w.integer("baud", link.serial.baud);
      break;
    case LinkKind::Tcp:
      w.string("host", link.tcp.host);
      w.integer("port", link.tcp.port);
      break;
    case LinkKind::Replay:
      w.string("store", link.replayStore);
      w.integer("session", link.replaySession);
      break;
    case LinkKind::Parport:
      w.string("device", link.parportDevice);
      break;
  }
}

void writeLinkFaults(TomlWriter& w, const LinkFaults& f, bool sensor) {
  w.number("delay_probability", f.delayProbability);
  w.ms("delay_ms", f.delay);
  w.number("drop_probability", f.dropUnitProbability);
  w.number("link_drop_probability", f.linkDropProbability);
  w.ms("link_drop_ms", f.linkDropDuration);
  if (sensor) {
    w.number("garble_sync_probability", f.garbleSyncProbability);
    w.number("garble_length_probability", f.garbleLengthProbability);
  }
  w.number("drop_byte_probability", f.dropByteProbability);
  w.number("garble_byte_probability", f.garbleByteProbability);
  w.list("delay_units", f.delayUnits);
  w.list("drop_units", f.dropUnits);
  w.list("drop_bytes", f.dropBytes);
  w.list("garble_bytes", f.garbleBytes);
  w.list("link_drops", f.linkDrops);
}

void writeAxis(TomlWriter& w, std::string_view name, const AxisConfig& axis) {
  w.table(name);
  w.integer("sign", axis.sign);
  w.number("min_deg", axis.limits.minDeg);
  w.number("max_deg", axis.limits.maxDeg);
  w.number("rate_deg_s", axis.profile.rateDegPerS);
  w.number("accel_deg_s2", axis.profile.accelDegPerS2);
  w.number("window_deg", axis.profile.windowDeg);
  w.ms("dwell_ms", axis.profile.dwell);
}

void writeTurntable(TomlWriter& w, const TurntableConfig& t) {
  w.table("turntable");
  w.string("driver", t.driver);
  writeLink(w, t.link);
  w.ms("reply_timeout_ms", t.replyTimeout);
  w.ms("reset_timeout_ms", t.resetTimeout);
  w.integer("retries", t.retries);
  writeAxis(w, "turntable.outer", t.outer);
  writeAxis(w, "turntable.inner", t.inner);
  if (t.link.kind != LinkKind::Sim) return;
  w.table("turntable.sim");
  w.boolean("angle_error", t.sim.angleErrorEnabled);
  w.number("outer_error_min_arcsec", t.sim.outerErrorMinArcsec);
  w.number("outer_error_max_arcsec", t.sim.outerErrorMaxArcsec);
  w.number("inner_error_min_arcsec", t.sim.innerErrorMinArcsec);
  w.number("inner_error_max_arcsec", t.sim.innerErrorMaxArcsec);
  // Written only when set, so that a bench without vibration keeps the text it always had.
  if (t.sim.vibrationArcsecPerDegS2 != TurntableSim{}.vibrationArcsecPerDegS2 ||
      t.sim.vibrationTau != TurntableSim{}.vibrationTau || t.sim.vibrationHz != TurntableSim{}.vibrationHz) {
    w.number("vibration_arcsec_per_deg_s2", t.sim.vibrationArcsecPerDegS2);
    w.ms("vibration_tau_ms", t.sim.vibrationTau);
    w.number("vibration_hz", t.sim.vibrationHz);
  }
  w.table("turntable.faults");
  writeLinkFaults(w, t.faults.link, false);
  w.string("following_error_axis", devices::axisName(t.faults.followingErrorAxis));
  w.list("following_error_at_ms", t.faults.followingErrorAt);
}

void writeStarSimulator(TomlWriter& w, const StarSimulatorConfig& s) {
  w.table("star_simulator");
  w.string("driver", s.driver);
  writeLink(w, s.link);
  w.ms("reply_timeout_ms", s.replyTimeout);
  w.integer("retries", s.retries);
  if (s.link.kind != LinkKind::Sim) return;
  w.table("star_simulator.sim");
  w.ms("settle_ms", s.sim.settle);
  w.ms("settle_jitter_ms", s.sim.settleJitter);
  w.number("magnitude_offset", s.sim.magnitudeOffset);
  w.number("flux_stability_sigma", s.sim.fluxStabilitySigma);
  w.table("star_simulator.faults");
  writeLinkFaults(w, s.faults.link, false);
  w.list("lamp_failure_at_ms", s.faults.lampFailureAt);
  w.list("over_temperature_at_ms", s.faults.overTemperatureAt);
}

void writeSensorSim(TomlWriter& w, const SensorSim& s) {
  w.table("sensor.sim");
  // The preset first: reading it sets every default the keys below then override.
  w.string("preset", devices::sim::toString(s.preset));
  if (s.designMagnitude) w.number("design_magnitude", *s.designMagnitude);
  w.number("clock_drift_ppm", s.clockDriftPpm);
  w.boolean("window_output", s.windowOutput);
  w.integer("window_side_px", s.windowSidePx);
  w.string("centroid_mode", devices::sim::toString(s.centroidMode));
  w.number("truth_noise_px", s.truthNoisePx);
  w.table("sensor.sim.optics");
  const analysis::SensorOptics& o = s.optics;
  w.number("fov_deg", o.fieldOfViewDeg);
  w.integer("detector_px", o.detectorPx);
  w.number("pitch_um", o.pixelPitchUm);
  w.number("principal_x_px", o.principalXPx);
  w.number("principal_y_px", o.principalYPx);
  w.number("mount_x_deg", o.mountXDeg);
  w.number("mount_y_deg", o.mountYDeg);
  w.number("mount_z_deg", o.mountZDeg);
  w.number("k1", o.distortion.k1);
  w.number("k2", o.distortion.k2);
  w.number("collimator_azimuth_deg", o.collimatorAzimuthDeg);
  w.number("collimator_elevation_deg", o.collimatorElevationDeg);
  w.number("aperture_mm", o.apertureMm);
  w.number("transmission", o.transmission);
  w.table("sensor.sim.pixel");
  w.number("sigma_px", s.pixel.sigmaPx);
  w.string("sensitive_area", analysis::toString(s.pixel.area));
  w.number("fill_factor", s.pixel.fillFactor);
  w.number("l_shape_aspect", s.pixel.lShapeAspect);
  w.boolean("mirror_y", s.pixel.mirrorY);
  w.table("sensor.sim.map");
  const devices::sim::SensorPixelMapParams& m = s.map;
  w.number("centre_scatter_px", m.centreScatterPx);
  w.number("shared_offset_x_px", m.sharedOffsetXPx);
  w.number("shared_offset_y_px", m.sharedOffsetYPx);
  w.number("fill_factor_scatter", m.fillFactorScatter);
  w.number("prnu", m.prnu);
  w.number("dsnu_grey", m.dsnuGrey);
  w.number("hot_pixel_fraction", m.hotPixelFraction);
  w.number("hot_pixel_grey", m.hotPixelGrey);
  w.integer("map_seed", static_cast<long long>(m.mapSeed));
  w.table("sensor.sim.field");
  const devices::sim::SensorFieldOpticsParams& f = s.field;
  w.number("illumination_cos_power", f.illuminationCosPower);
  w.number("vignetting_at_edge", f.vignettingAtEdge);
  w.number("sigma_growth_at_edge", f.sigmaGrowthAtEdge);
  w.number("coma_weight_at_edge", f.comaWeightAtEdge);
  w.number("coma_shift_at_edge_px", f.comaShiftAtEdgePx);
  w.number("coma_sigma_px", f.comaSigmaPx);
  w.number("astigmatism_on_axis", f.astigmatismOnAxis);
  w.number("astigmatism_at_edge", f.astigmatismAtEdge);
  w.number("focal_plane_tilt_at_edge", f.focalPlaneTiltAtEdge);
  w.table("sensor.sim.photometry");
  const SensorPhotometry& p = s.photometry;
  w.integer("band_lo_nm", p.bandLoNm);
  w.integer("band_hi_nm", p.bandHiNm);
  w.number("qe_at_lo", p.qeAtLo);
  w.number("qe_at_hi", p.qeAtHi);
  w.number("zero_point_scale", p.zeroPointScale);
  w.number("gain", p.analogGain);
  w.number("full_well_e", p.fullWellE);
  w.integer("adc_bits", p.adcBits);
  w.table("sensor.sim.noise");
  w.boolean("shot_noise", s.noise.shotNoise);
  w.number("background_mean_grey", s.noise.backgroundMeanGrey);
  w.number("background_std_grey", s.noise.backgroundStdGrey);
  w.number("read_noise_e", s.noise.readNoiseE);
  w.table("sensor.sim.on_board");
  w.number("threshold_grey", s.onBoard.thresholdGrey);
  w.integer("centroid_window_px", s.onBoard.centroidWindowPx);
  w.number("blend_distance_px", s.onBoard.blendDistancePx);
}

void writeSensorDataSheet(TomlWriter& w, const SensorDataSheet& d) {
  w.table("sensor.photometry");
  w.number("gain_e_per_grey", d.gainEPerGrey);
  w.number("read_noise_e", d.readNoiseE);
  w.number("sigma_px", d.sigmaPx);
  w.string("sensitive_area", analysis::toString(d.area));
  w.number("fill_factor", d.fillFactor);
  w.number("background_mean_grey", d.backgroundMeanGrey);
  w.integer("centroid_window_px", d.centroidWindowPx);
}

void writeSensor(TomlWriter& w, const SensorConfig& s) {
  w.table("sensor");
  writeLink(w, s.link);
  w.string("model", s.model);
  w.string("serial_number", s.serialNumber);
  w.number("frame_rate_hz", s.frameRateHz);
  w.number("exposure_ms", static_cast<double>(s.exposure.count()) / 1000.0);
  w.ms("frame_timeout_ms", s.frameTimeout);
  // The optics also serve a real bench's analysis (its geometry), but the reader takes the
  // [sensor.sim] tables for simulated sensors only, and [sensor.photometry] for real ones only.
  if (s.link.kind != LinkKind::Sim) {
    if (s.photometry) writeSensorDataSheet(w, *s.photometry);
    return;
  }
  writeSensorSim(w, s.sim);
  w.table("sensor.faults");
  const SensorFaults& f = s.faults;
  writeLinkFaults(w, f.link, true);
  w.number("star_lost_probability", f.starLostProbability);
  w.list("star_lost_during_ms", f.starLostDuring);
  w.number("spurious_star_probability", f.spuriousStarProbability);
  w.number("spurious_star_dx_px", f.spuriousStarDxPx);
  w.number("spurious_star_dy_px", f.spuriousStarDyPx);
  w.number("spurious_star_magnitude", f.spuriousStarMagnitude);
  w.number("dropped_frame_probability", f.droppedFrameProbability);
  w.list("dropped_frames_during_ms", f.droppedFramesDuring);
}

}  // namespace

std::string benchConfigToToml(const BenchConfig& bench) {
  TomlWriter w;
  w.table("bench");
  w.string("name", bench.name);
  w.string("clock", toString(bench.clock));
  w.integer("seed", static_cast<long long>(bench.seed));
  writeTurntable(w, bench.turntable);
  writeStarSimulator(w, bench.starSimulator);
  writeSensor(w, bench.sensor);
  if (!bench.archive.url.empty()) {
    w.table("archive");
    w.string("url", bench.archive.url);
    w.string("push", toString(bench.archive.push));
  }
  return "# The effective bench configuration of this session, every key written out.\n" + w.take();
}

}  // namespace sb::acq
