// `starbench model scurve`: the paper's analytic S-curve (eq. 13-15) next to the curve obtained by
// direct pixel integration and centroiding. All the numerics are analysis::simulateScurve; this
// file only maps the command line onto it and prints the result.

#include <fmt/core.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "analysis/random_error_bound.h"
#include "analysis/scurve_simulation.h"
#include "commands.h"

namespace sb::app {
namespace {

struct ModelScurveArgs {
  double sigmaPx = 0.5;
  double fillFactor = 0.8;
  std::string side = "right";
  std::optional<int> window;
  std::optional<double> energy;
  std::optional<double> threshold;
  std::optional<std::string> convention;
  std::optional<double> background;
  std::optional<double> noiseStd;
  std::optional<std::uint64_t> seed;
  std::optional<double> fullWell;
  bool quantise = false;
  double y0Px = 0.0;
  bool json = false;
};

Result<analysis::SensitiveArea> parseSide(const std::string& side) {
  // The command line says "centre" for the centred square, as the issue and docs do.
  if (side == "centre" || side == "center") return analysis::SensitiveArea::CentredSquare;
  auto parsed = analysis::parseSensitiveArea(side);
  if (!parsed) {
    return fail(
        Errc::InvalidArgument,
        fmt::format("--side must be one of left, right, top, bottom, centre, l-shape, full; got '{}'", side));
  }
  return parsed;
}

// Options that only mean something together with another one.
Status checkCompanions(const ModelScurveArgs& args) {
  if (args.threshold && !args.energy)
    return fail(Errc::InvalidArgument, "--threshold needs --energy (the spot's total grey level)");
  if (args.convention && !args.threshold)
    return fail(Errc::InvalidArgument, "--convention needs --threshold");
  if (args.noiseStd && !args.energy)
    return fail(Errc::InvalidArgument, "--noise-std needs --energy (the spot's total grey level)");
  if (args.background && !args.energy)
    return fail(Errc::InvalidArgument, "--background needs --energy (the spot's total grey level)");
  if (args.seed && !args.noiseStd)
    return fail(Errc::InvalidArgument, "--seed needs --noise-std (nothing else is random)");
  if (args.fullWell && !args.energy)
    return fail(Errc::InvalidArgument, "--full-well needs --energy (the spot's total grey level)");
  if (args.quantise && !args.energy)
    return fail(Errc::InvalidArgument, "--quantise needs --energy (the spot's total grey level)");
  return {};
}

Result<analysis::ScurveOptions> toOptions(const ModelScurveArgs& args) {
  if (auto ok = checkCompanions(args); !ok) return tl::unexpected(ok.error());
  auto side = parseSide(args.side);
  if (!side) return tl::unexpected(side.error());
  analysis::ScurveOptions options;
  options.sigmaPx = args.sigmaPx;
  options.side = *side;
  options.fillFactor = args.fillFactor;
  options.windowSize = args.window.value_or(0);
  options.energy = args.energy;
  options.threshold = args.threshold;
  if (args.convention) {
    if (*args.convention == "raw") {
      options.convention = analysis::ThresholdConvention::Raw;
    } else if (*args.convention == "subtract") {
      options.convention = analysis::ThresholdConvention::Subtract;
    } else {
      return fail(Errc::InvalidArgument,
                  fmt::format("--convention must be raw or subtract, got '{}'", *args.convention));
    }
  }
  options.backgroundGrey = args.background.value_or(0.0);
  options.noiseStdGrey = args.noiseStd.value_or(0.0);
  options.seed = args.seed.value_or(1);
  options.fullWellGrey = args.fullWell;
  options.quantise = args.quantise;
  options.y0Px = args.y0Px;
  if (auto ok = options.validate(); !ok) {
    Error error = ok.error();
    // analysis names the option --noise; the command line calls it --noise-std.
    if (auto at = error.message.find("--noise "); at != std::string::npos)
      error.message.replace(at, 8, "--noise-std ");
    return tl::unexpected(error);
  }
  return options;
}

std::string sideName(analysis::SensitiveArea area) {
  return area == analysis::SensitiveArea::CentredSquare ? "centre" : std::string(analysis::toString(area));
}

void printJson(const analysis::ScurveOptions& options, const analysis::ScurveResult& result) {
  nlohmann::json curve = nlohmann::json::array();
  for (const auto& p : result.points) {
    nlohmann::json point{{"x0", p.x0Px}, {"analytic", p.analyticPx}, {"usable", p.usable}};
    point["integrated"] = p.usable ? nlohmann::json(p.integratedPx) : nlohmann::json(nullptr);
    if (!p.usable) point["status"] = std::string(analysis::describe(p.status));
    curve.push_back(std::move(point));
  }
  nlohmann::json out{
      {"sigma_px", options.sigmaPx},
      {"fill_factor", options.fillFactor},
      {"side", sideName(options.side)},
      {"window", result.windowSize},
      {"amplitude_px", result.model.amplitudePx},
      {"phase_rad", result.model.phaseRad},
      {"offset_px", result.model.offsetPx},
      {"normalized",
       {{"amplitude_px", result.normalised.amplitudePx}, {"phase_rad", result.normalised.phaseRad}}},
      {"max_difference_px", result.maxAbsDifferencePx},
      {"unusable_points", result.unusablePoints},
      {"notes", result.notes},
      {"curve", curve},
  };
  if (options.energy) out["energy"] = *options.energy;
  if (options.threshold) out["threshold"] = *options.threshold;
  fmt::print("{}\n", out.dump(2));
}

void printText(const analysis::ScurveOptions& options, const analysis::ScurveResult& result) {
  fmt::print("S-curve model: sigma {:.3f} px, fill factor {:.3f}, sensitive area {}, window {}x{}\n",
             options.sigmaPx, options.fillFactor, sideName(options.side), result.windowSize,
             result.windowSize);
  fmt::print("analytic (eq. 13-15):  A = {:+.6f} px  phi = {:+.6f} rad  B = {:+.6f} px\n",
             result.model.amplitudePx, result.model.phaseRad, result.model.offsetPx);
  fmt::print("normalised (eq. 16):   A = {:+.6f} px  phi = {:+.6f} rad\n", result.normalised.amplitudePx,
             result.normalised.phaseRad);
  fmt::print("\n{:>6}  {:>12}  {:>12}  {:>12}\n", "x0", "analytic", "integrated", "difference");
  for (const auto& p : result.points) {
    if (p.usable) {
      fmt::print("{:6.2f}  {:+12.6f}  {:+12.6f}  {:+12.2e}\n", p.x0Px, p.analyticPx, p.integratedPx,
                 p.analyticPx - p.integratedPx);
    } else {
      fmt::print("{:6.2f}  {:+12.6f}  {:>12}  ({})\n", p.x0Px, p.analyticPx, "-",
                 analysis::describe(p.status));
    }
  }
  fmt::print("\nlargest |analytic - integrated|: {:.3e} px over {} usable points\n",
             result.maxAbsDifferencePx, static_cast<int>(result.points.size()) - result.unusablePoints);
  for (const auto& note : result.notes) fmt::print("note: {}\n", note);
}

int runModelScurve(const ModelScurveArgs& args) {
  auto options = toOptions(args);
  if (!options) {
    fmt::print(stderr, "starbench model scurve: {}\n", options.error().message);
    return kExitUsage;
  }
  auto result = analysis::simulateScurve(*options);
  if (!result) {
    fmt::print(stderr, "starbench model scurve: {}\n", result.error().message);
    return result.error().code == Errc::InvalidArgument ? kExitUsage : kExitFailed;
  }
  if (args.json) {
    printJson(*options, *result);
  } else {
    printText(*options, *result);
  }
  return kExitOk;
}

struct ModelCrlbArgs {
  double signal = 0.0;
  double background = 0.0;
  double readNoise = 0.0;
  std::optional<double> gain;  // e- per grey level: the three above are then grey levels
  double sigmaPx = 0.5;
  double fillFactor = 1.0;
  std::string side = "full";
  int window = 5;
  int phaseSteps = 8;
  bool json = false;
};

// `starbench model crlb`: the random-error bound for given photometry (analysis/random_error_bound.h).
int runModelCrlb(const ModelCrlbArgs& args) {
  auto area = parseSide(args.side);
  if (!area) {
    fmt::print(stderr, "starbench model crlb: {}\n", area.error().message);
    return kExitUsage;
  }
  if (args.gain && !(*args.gain > 0.0)) {
    fmt::print(stderr, "starbench model crlb: --gain must be > 0 e- per grey level, got {}\n", *args.gain);
    return kExitUsage;
  }
  const double scale = args.gain.value_or(1.0);
  analysis::PhotometricParams p;
  p.signalElectrons = args.signal * scale;
  p.backgroundElectrons = args.background * scale;
  p.readNoiseElectrons = args.readNoise * scale;
  p.sigmaPx = args.sigmaPx;
  p.area = *area;
  p.fillFactor = args.fillFactor;
  p.windowSidePx = args.window;
  p.phaseSteps = args.phaseSteps;
  auto bound = analysis::randomErrorBound(p);
  if (!bound) {
    fmt::print(stderr, "starbench model crlb: {}\n", bound.error().message);
    return bound.error().code == Errc::InvalidArgument ? kExitUsage : kExitFailed;
  }
  if (args.json) {
    const nlohmann::json out{{"signal_e", p.signalElectrons},
                             {"background_e", p.backgroundElectrons},
                             {"read_noise_e", p.readNoiseElectrons},
                             {"sigma_px", p.sigmaPx},
                             {"side", args.side},
                             {"fill_factor", p.fillFactor},
                             {"window", p.windowSidePx},
                             {"positions", bound->positions},
                             {"crlb_x_px", bound->meanXPx},
                             {"crlb_y_px", bound->meanYPx},
                             {"crlb_x_range_px", {bound->minXPx, bound->maxXPx}},
                             {"crlb_y_range_px", {bound->minYPx, bound->maxYPx}}};
    fmt::print("{}\n", out.dump(2));
    return kExitOk;
  }
  fmt::print(
      "CRLB of the centroid: {:.0f} e- signal, {:.2f} e- background, {:.2f} e- read noise, sigma {:.3f} px, "
      "{} FF {:.2f}, {}x{} window, mean over {} sub-pixel positions\n",
      p.signalElectrons, p.backgroundElectrons, p.readNoiseElectrons, p.sigmaPx, args.side, p.fillFactor,
      p.windowSidePx, p.windowSidePx, bound->positions);
  fmt::print("x: {:.5f} px (range {:.5f} .. {:.5f})\ny: {:.5f} px (range {:.5f} .. {:.5f})\n", bound->meanXPx,
             bound->minXPx, bound->maxXPx, bound->meanYPx, bound->minYPx, bound->maxYPx);
  return kExitOk;
}

}  // namespace

void registerModelCommands(CLI::App& app, CommandRegistry& registry) {
  auto* model = app.add_subcommand(
      "model", "the analytic S-curve model, the Cramer-Rao bound, compensation model files");
  model->require_subcommand(1);
  auto* scurve = model->add_subcommand(
      "scurve",
      "analytic A, phi, B (eq. 13-15) and the S-curve by direct pixel integration and centroiding along x "
      "(x0 = 0.02 i, i = 0..50, y0 = 0)");
  auto args = std::make_shared<ModelScurveArgs>();
  scurve->add_option("--sigma", args->sigmaPx, "Gaussian spot radius sigma (px)")->capture_default_str();
  scurve->add_option("--fill-factor", args->fillFactor, "fill factor FF in (0, 1]")->capture_default_str();
  scurve->add_option("--side", args->side, "sensitive area: left|right|top|bottom|centre|l-shape|full")
      ->capture_default_str();
  scurve->add_option("--window", args->window,
                     "odd window side in pixels (default: 2 (ceil(9 sigma) + 2) + 1, so that truncation is "
                     "negligible: 15x15 at sigma 0.5)");
  scurve->add_option("--energy", args->energy, "total grey level of the spot on a detector of full pixels");
  scurve->add_option("--threshold", args->threshold, "grey-level threshold (pixels at or above take part)");
  scurve->add_option("--convention", args->convention,
                     "centre of gravity weights: raw | subtract (grey - threshold)");
  scurve->add_option("--background", args->background, "background grey level added to every pixel");
  scurve->add_option("--noise-std", args->noiseStd, "Gaussian noise std (grey levels)");
  scurve->add_option("--seed", args->seed, "seed of the noise");
  scurve->add_option("--full-well", args->fullWell, "saturation level (grey)");
  scurve->add_flag("--quantise", args->quantise, "round pixels to integer grey levels");
  scurve->add_option("--y0", args->y0Px, "spot y position (px)")->capture_default_str();
  scurve->add_flag("--json", args->json, "print one JSON object");
  scurve->callback([&registry, args] { registry.select([args] { return runModelScurve(*args); }); });

  auto* crlb = model->add_subcommand(
      "crlb",
      "Cramer-Rao bound of the centroid's random error for given photometry, over the sub-pixel phase");
  auto c = std::make_shared<ModelCrlbArgs>();
  crlb->add_option("--signal", c->signal, "star signal (e-, or grey levels with --gain)")->required();
  crlb->add_option("--background", c->background, "background per pixel (e-, or grey)")
      ->capture_default_str();
  crlb->add_option("--read-noise", c->readNoise, "read noise rms per pixel (e-, or grey)")
      ->capture_default_str();
  crlb->add_option("--gain", c->gain, "electrons per grey level: the three above are grey levels");
  crlb->add_option("--sigma", c->sigmaPx, "Gaussian spot radius sigma (px)")->capture_default_str();
  crlb->add_option("--fill-factor", c->fillFactor, "fill factor FF in (0, 1]")->capture_default_str();
  crlb->add_option("--side", c->side, "sensitive area: left|right|top|bottom|centre|l-shape|full")
      ->capture_default_str();
  crlb->add_option("--window", c->window, "odd window side (px)")->capture_default_str();
  crlb->add_option("--phase-steps", c->phaseSteps, "sub-pixel lattice per axis")->capture_default_str();
  crlb->add_flag("--json", c->json, "print one JSON object");
  crlb->callback([&registry, c] { registry.select([c] { return runModelCrlb(*c); }); });

  registerModelExport(*model, registry);
}

}  // namespace sb::app
