// The JSON and text forms of a session's analysis. The paper's figures quoted beside ours are those
// of /work/shared/reference/paper-digest.md (Wei, Xu & Zhang 2013, section 4 and Table 2).

#include "session_analysis_output.h"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "paper_figures.h"

namespace sb::app {
namespace {

using analysis::CalibParam;
using analysis::ScanAxis;

std::string_view imageAxis(ScanAxis axis) {
  return axis == ScanAxis::Outer ? "x" : "y";
}
std::string_view turntableAxis(ScanAxis axis) {
  return axis == ScanAxis::Outer ? "outer" : "inner";
}

template <class T>
void putIf(nlohmann::json& j, const char* key, const std::optional<T>& value) {
  if (value) j[key] = *value;
}

nlohmann::json harmonicsJson(const analysis::ScurveScanResult& s) {
  auto array = nlohmann::json::array();
  if (s.harmonic) {
    for (const auto& t : s.harmonic->terms) {
      array.push_back({{"k", t.order},
                       {"amplitude_px", t.amplitudePx},
                       {"amplitude_se_px", t.amplitudeSePx},
                       {"phase_rad", t.phaseRad},
                       {"phase_se_rad", t.phaseSeRad}});
    }
    return array;
  }
  // The sine model is the first harmonic alone.
  array.push_back({{"k", 1},
                   {"amplitude_px", s.sine.model.amplitudePx},
                   {"amplitude_se_px", s.sine.amplitudeSePx},
                   {"phase_rad", s.sine.model.phaseRad},
                   {"phase_se_rad", s.sine.phaseSeRad}});
  return array;
}

nlohmann::json scurveJson(const analysis::ScurveScanResult& s) {
  nlohmann::json j{
      {"sequence", s.ordinal},
      {"name", s.name},
      {"procedure", s.procedure},
      {"axis", imageAxis(s.scannedAxis)},
      {"scanned_axis", turntableAxis(s.scannedAxis)},
      {"positions", s.positions},
      {"outer_deg", s.outerDeg},
      {"inner_deg", s.innerDeg},
      {"field_deg", s.fieldAngleDeg},
      {"scale_px_per_deg", s.scalePxPerDeg},
      {"span_px", s.spanPx},
      {"peak_to_peak_px", s.peakToPeakPx},
      {"amplitude_px", s.sine.model.amplitudePx},
      {"amplitude_se_px", s.sine.amplitudeSePx},
      {"phase_rad", s.sine.model.phaseRad},
      {"phase_se_rad", s.sine.phaseSeRad},
      {"phase_convention", "referred to the estimated true position (phi - 2 pi B)"},
      {"offset_px", s.sine.model.offsetPx},
      {"fit_residual_std_px", s.sine.quality.residualStdPx},
      {"fit_usable", s.fitUsable},
      {"fit_note", s.fitNote},
      {"harmonics", harmonicsJson(s)},
      {"std_before_px", s.stdBeforePx},
  };
  putIf(j, "phase_eq16_rad", s.phaseEq16Rad);
  putIf(j, "offset_eq16_px", s.offsetEq16Px);
  putIf(j, "std_after_px", s.stdAfterPx);
  putIf(j, "improvement_pct", s.improvementPct);
  putIf(j, "std_after_given_model_px", s.stdAfterGivenModelPx);
  putIf(j, "improvement_given_model_pct", s.improvementGivenModelPct);
  if (s.outOfSample) {
    j["out_of_sample"] = {{"harmonics", s.outOfSample->harmonics},
                          {"folds", s.outOfSample->folds},
                          {"in_sample_rms_px", s.outOfSample->inSampleRmsPx},
                          {"out_of_sample_rms_px", s.outOfSample->outOfSampleRmsPx},
                          {"ratio", s.outOfSample->ratio}};
  }
  return j;
}

nlohmann::json fieldRowJson(const analysis::FieldTableRow& r) {
  nlohmann::json j{{"name", r.name},
                   {"procedure", r.procedure},
                   {"axis", imageAxis(r.axis)},
                   {"centre", r.centre},
                   {"outer_deg", r.outerDeg},
                   {"inner_deg", r.innerDeg},
                   {"field_deg", r.fieldAngleDeg},
                   {"std_before_px", r.stdBeforePx},
                   {"std_after_own_model_px", r.stdAfterOwnModelPx},
                   {"improvement_own_model_pct", r.improvementOwnModelPct}};
  putIf(j, "std_after_centre_model_px", r.stdAfterCentreModelPx);
  putIf(j, "improvement_centre_model_pct", r.improvementCentreModelPct);
  return j;
}

nlohmann::json scurve2dJson(const analysis::Scurve2dResult& g) {
  auto rows = nlohmann::json::array();
  for (const auto& r : g.rows) {
    rows.push_back({{"name", r.name},
                    {"cross_deg", r.crossDeg},
                    {"cross_subpixel", r.crossSubPixel},
                    {"amplitude_px", r.amplitudePx},
                    {"phase_rad", r.phaseRad},
                    {"std_before_px", r.stdBeforePx},
                    {"std_after_own_model_px", r.stdAfterOwnModelPx},
                    {"improvement_own_model_pct", r.improvementOwnModelPct},
                    {"std_after_first_model_px", r.stdAfterFirstModelPx},
                    {"improvement_first_model_pct", r.improvementFirstModelPct},
                    {"one_dimensional_holds", r.oneDimensionalHolds}});
  }
  return {{"name", g.name},
          {"axis", imageAxis(g.scannedAxis)},
          {"amplitude_min_px", g.amplitudeMinPx},
          {"amplitude_max_px", g.amplitudeMaxPx},
          {"phase_spread_rad", g.phaseSpreadRad},
          {"holds", g.holds},
          {"assessment", g.assessment},
          {"rows", std::move(rows)}};
}

nlohmann::json randomJson(const analysis::RandomErrorResult& r) {
  nlohmann::json j{{"sequence", r.ordinal},    {"name", r.name}, {"procedure", r.procedure},
                   {"positions", r.positions}, {"x_px", r.xPx},  {"y_px", r.yPx}};
  if (r.bound) {
    j["crlb_x_px"] = r.bound->boundXPx;
    j["crlb_y_px"] = r.bound->boundYPx;
    j["ratio_x"] = r.bound->ratioX;
    j["ratio_y"] = r.bound->ratioY;
  }
  return j;
}

nlohmann::json accuracyJson(const analysis::AngleComponents& a) {
  return {{"x", a.xArcsec}, {"y", a.yArcsec}, {"total", a.totalArcsec}};
}

nlohmann::json calibrationJson(const analysis::CalibrationOutcome& c) {
  const auto& before = c.result.before;
  const auto& cal = before.calibration;
  nlohmann::json parameters = nlohmann::json::object();
  for (std::size_t i = 0; i < analysis::kCalibParamCount; ++i) {
    const auto p = static_cast<CalibParam>(i);
    const bool fitted = std::find(cal.fitted.begin(), cal.fitted.end(), p) != cal.fitted.end();
    nlohmann::json entry{{"value", cal.value(p)}, {"fitted", fitted}};
    if (fitted) entry["se"] = cal.standardError(p);
    parameters[std::string(analysis::calibParamName(p))] = std::move(entry);
  }
  nlohmann::json j{
      {"sequence", c.ordinal},
      {"name", c.name},
      {"positions", cal.positionsUsed},
      {"positions_missing", cal.positionsMissing},
      {"focal_length_px", cal.value(CalibParam::FocalLength)},
      {"focal_length_se_px", cal.standardError(CalibParam::FocalLength)},
      {"principal_point_px", {cal.value(CalibParam::PrincipalX), cal.value(CalibParam::PrincipalY)}},
      {"k1", cal.value(CalibParam::K1)},
      {"k1_se", cal.standardError(CalibParam::K1)},
      {"roll_deg", cal.value(CalibParam::MountZ)},
      {"roll_se_deg", cal.standardError(CalibParam::MountZ)},
      {"rms_residual_px", cal.rmsResidualPx},
      {"condition_number", cal.conditionNumber},
      {"parameters", std::move(parameters)},
  };
  if (before.accuracy) j["accuracy_arcsec"]["before"] = accuracyJson(before.accuracy->rms);
  if (c.result.after) {
    j["model_source"] = c.modelSource;
    j["rms_residual_after_px"] = c.result.after->calibration.rmsResidualPx;
    if (c.result.after->accuracy) j["accuracy_arcsec"]["after"] = accuracyJson(c.result.after->accuracy->rms);
  }
  if (c.result.improvementPct) j["improvement_pct"] = accuracyJson(*c.result.improvementPct);
  return j;
}

nlohmann::json driftJson(const analysis::DriftReport& d) {
  auto points = nlohmann::json::array();
  for (const auto& p : d.points) points.push_back({{"time_s", p.timeS}, {"x_px", p.xPx}, {"y_px", p.yPx}});
  return {{"outer_deg", d.outerDeg},
          {"inner_deg", d.innerDeg},
          {"revisits", d.points.size()},
          {"range_x_px", d.rangeXPx},
          {"range_y_px", d.rangeYPx},
          {"slope_x_px_per_hour", d.slopeXPxPerHour},
          {"slope_y_px_per_hour", d.slopeYPxPerHour},
          {"matters", d.matters},
          {"assessment", d.assessment},
          {"points", std::move(points)}};
}

using PaperFieldRow = paper::FieldRow;

// The paper's Table 2 scans are along x with the inner frame at 0.
std::optional<PaperFieldRow> paperRowFor(const analysis::FieldTableRow& r) {
  if (r.axis != ScanAxis::Outer || std::abs(r.innerDeg) > 1e-9) return std::nullopt;
  for (const auto& p : paper::kTable2) {
    if (std::abs(p.outerDeg - r.outerDeg) < 1e-6) return p;
  }
  return std::nullopt;
}

std::string optionalPx(const std::optional<double>& v) {
  return v ? fmt::format("{:.4f}", *v) : "   -  ";
}
std::string optionalPct(const std::optional<double>& v) {
  return v ? fmt::format("{:5.1f} %", *v) : "   -   ";
}

void appendScurve(std::string& out, const analysis::ScurveScanResult& s) {
  out += fmt::format(
      "  {} ({} along {}, {} positions from outer {:.5f} / inner {:.5f} deg, field {:.2f} deg)\n", s.name,
      s.procedure, imageAxis(s.scannedAxis), s.positions, s.outerDeg, s.innerDeg, s.fieldAngleDeg);
  out +=
      fmt::format("    sine fit: A = {:.6f} px (se {:.6f}), phi = {:+.6f} rad (se {:.6f}), B = {:+.6f} px\n",
                  s.sine.model.amplitudePx, s.sine.amplitudeSePx, s.sine.model.phaseRad, s.sine.phaseSeRad,
                  s.sine.model.offsetPx);
  out += "      phi referred to the estimated true position";
  if (s.phaseEq16Rad) {
    out += fmt::format("; eq. 16 form (referred to the true position): phi = {:+.6f} rad, B = {:+.6f} px\n",
                       *s.phaseEq16Rad, s.offsetEq16Px.value_or(0.0));
  } else {
    out += "; eq. 16 form not computed (see below)\n";
  }
  if (s.harmonic) {
    out += fmt::format("    {} harmonics:", s.harmonic->terms.size());
    for (const auto& t : s.harmonic->terms)
      out += fmt::format(" k{} {:.5f} px {:+.3f} rad;", t.order, t.amplitudePx, t.phaseRad);
    out += "\n";
  }
  if (s.outOfSample) {
    out += fmt::format(
        "    out of sample ({}-fold, {} harmonic(s)): in sample {:.6f} px, held out {:.6f} px (x{:.2f})\n",
        s.outOfSample->folds, s.outOfSample->harmonics, s.outOfSample->inSampleRmsPx,
        s.outOfSample->outOfSampleRmsPx, s.outOfSample->ratio);
  }
  if (s.stdAfterPx && s.improvementPct) {
    out += fmt::format("    compensation: std before {:.6f} px, after {:.6f} px, improvement {:.2f} %\n",
                       s.stdBeforePx, *s.stdAfterPx, *s.improvementPct);
  } else {
    out +=
        fmt::format("    compensation: std before {:.6f} px; not compensated (see below)\n", s.stdBeforePx);
  }
  if (s.stdAfterGivenModelPx && s.improvementGivenModelPct) {
    out += fmt::format("    with the given model: after {:.6f} px, improvement {:.2f} %\n",
                       *s.stdAfterGivenModelPx, *s.improvementGivenModelPct);
  }
  if (!s.fitUsable) out += "    fit not usable: " + s.fitNote + "\n";
}

bool isCentre(const analysis::ScurveScanResult& s) {
  return std::abs(s.outerDeg) < 1e-9 && std::abs(s.innerDeg) < 1e-9;
}

void appendFieldTable(std::string& out, const analysis::FieldTable& table) {
  out += "\nTable 2: S-curve compensation across the field, each scan with the centre model and its own\n";
  out += fmt::format(
      "  {:<14} {:>4} {:>9} {:>9} {:>7} | {:>8} {:>8} {:>8} | {:>8} {:>8} | paper: {:>6} {:>6} {:>7}\n",
      "scan", "axis", "outer deg", "inner deg", "field", "before", "centre", "improv.", "own", "improv.",
      "before", "after", "improv.");
  for (const auto& r : table.rows) {
    std::string paper = "      -";
    if (auto p = paperRowFor(r))
      paper = fmt::format("{:6.3f} {:6.3f} {:5.1f} %", p->beforePx, p->afterPx, p->improvementPct);
    out += fmt::format(
        "  {:<14} {:>4} {:9.5f} {:9.5f} {:7.2f} | {:8.4f} {:>8} {:>8} | {:8.4f} {:6.1f} % | {}\n",
        r.name + (r.centre ? " *" : ""), imageAxis(r.axis), r.outerDeg, r.innerDeg, r.fieldAngleDeg,
        r.stdBeforePx, optionalPx(r.stdAfterCentreModelPx), optionalPct(r.improvementCentreModelPct),
        r.stdAfterOwnModelPx, r.improvementOwnModelPct, paper);
  }
  out += "  (* the centre scan whose model compensates its axis; std in px)\n";
}

void appendCalibration(std::string& out, const analysis::CalibrationOutcome& c) {
  const auto& cal = c.result.before.calibration;
  out += fmt::format("\nSection 5: calibration from grid '{}' ({} positions, {} missing)\n", c.name,
                     cal.positionsUsed, cal.positionsMissing);
  out += fmt::format(
      "  focal length {:.3f} px (se {:.3f}), principal point ({:.3f}, {:.3f}) px, k1 {:+.3e} (se {:.1e})\n",
      cal.value(CalibParam::FocalLength), cal.standardError(CalibParam::FocalLength),
      cal.value(CalibParam::PrincipalX), cal.value(CalibParam::PrincipalY), cal.value(CalibParam::K1),
      cal.standardError(CalibParam::K1));
  out += fmt::format(
      "  roll about the boresight {:+.5f} deg (se {:.5f}), rms residual {:.5f} px, condition {:.0f}\n",
      cal.value(CalibParam::MountZ), cal.standardError(CalibParam::MountZ), cal.rmsResidualPx,
      cal.conditionNumber);
  out += "  single-star accuracy (1 sigma, arcsec)      x       y   total | paper:   x     y  total\n";
  if (c.result.before.accuracy) {
    const auto& a = c.result.before.accuracy->rms;
    out += fmt::format(
        "    before compensation               {:7.3f} {:7.3f} {:7.3f} |        3.1   2.7   4.1\n", a.xArcsec,
        a.yArcsec, a.totalArcsec);
  }
  if (c.result.after && c.result.after->accuracy) {
    const auto& a = c.result.after->accuracy->rms;
    out += fmt::format(
        "    after compensation                {:7.3f} {:7.3f} {:7.3f} |        2.0   1.9   2.8\n", a.xArcsec,
        a.yArcsec, a.totalArcsec);
    out += fmt::format("      (models: {})\n", c.modelSource);
  }
  if (c.result.improvementPct) {
    const auto& i = *c.result.improvementPct;
    out += fmt::format(
        "    improvement                       {:6.1f}% {:6.1f}% {:6.1f}% |       35.5% 29.6% 31.7%\n",
        i.xArcsec, i.yArcsec, i.totalArcsec);
  }
}

}  // namespace

Result<analysis::TruthMethod> parseMethod(const std::string& method) {
  if (auto parsed = analysis::parseTruthMethod(method)) return *parsed;
  return fail(Errc::InvalidArgument,
              fmt::format("--method must be optics, linear or joint; got '{}'", method));
}

nlohmann::json analysisOptionsJson(const analysis::SessionAnalysisOptions& options,
                                   const std::string& modelSource) {
  nlohmann::json j{{"method", analysis::truthMethodName(options.method)},
                   {"harmonics", options.harmonics},
                   {"folds", options.folds},
                   {"drift_corrected", options.driftCorrected},
                   {"fit_k2", options.calibration.fitK2},
                   {"weighted_calibration", options.calibration.weighted},
                   {"allow_missing_positions", options.calibration.allowMissingPositions}};
  if (!modelSource.empty()) j["model"] = modelSource;
  return j;
}

nlohmann::json sessionAnalysisJson(std::int64_t session, const analysis::SessionAnalysis& result) {
  nlohmann::json j{{"schema", kAnalysisJsonSchema}, {"session", session}};
  auto sequences = nlohmann::json::array();
  for (const auto& s : result.scurves) sequences.push_back(scurveJson(s));
  j["sequences"] = std::move(sequences);
  if (result.fieldTable) {
    auto rows = nlohmann::json::array();
    for (const auto& r : result.fieldTable->rows) rows.push_back(fieldRowJson(r));
    j["field_table"] = std::move(rows);
  }
  if (!result.scurve2d.empty()) {
    auto groups = nlohmann::json::array();
    for (const auto& g : result.scurve2d) groups.push_back(scurve2dJson(g));
    j["scurve_2d"] = std::move(groups);
  }
  if (!result.randomErrors.empty()) {
    auto rows = nlohmann::json::array();
    for (const auto& r : result.randomErrors) rows.push_back(randomJson(r));
    j["random_error"] = std::move(rows);
  }
  if (result.calibration) j["calibration"] = calibrationJson(*result.calibration);
  if (result.drift) j["drift"] = driftJson(*result.drift);
  if (result.centreModels) j["centre_models"] = result.centreModelNames;
  auto notComputed = nlohmann::json::array();
  for (const auto& n : result.notComputed) notComputed.push_back({{"what", n.what}, {"why", n.why}});
  j["not_computed"] = std::move(notComputed);
  return j;
}

std::string sessionAnalysisText(std::int64_t session, const analysis::SessionAnalysis& result) {
  std::string out = fmt::format("analysis of session {}\n", session);
  if (!result.randomErrors.empty()) {
    out += "\nSection 4, random error (mean over positions of the std of each position's centroids)\n";
    for (const auto& r : result.randomErrors) {
      out += fmt::format("  {} ({}, {} positions): x {:.5f} px, y {:.5f} px | paper: {:.4f} px\n", r.name,
                         r.procedure, r.positions, r.xPx, r.yPx, paper::kRandomErrorPx);
      if (r.bound) {
        out += fmt::format(
            "    Cramer-Rao bound x {:.5f} px, y {:.5f} px; measured / bound x {:.2f}, y {:.2f}\n",
            r.bound->boundXPx, r.bound->boundYPx, r.bound->ratioX, r.bound->ratioY);
      }
    }
  }
  if (!result.scurves.empty()) {
    out +=
        "\nSection 4, S-curves (paper, centre x scan: A = 0.062 px, phi = -2.56 rad; std 0.048 -> 0.027 px, "
        "43.8 %)\n";
    for (const auto& s : result.scurves) {
      if (isCentre(s)) appendScurve(out, s);
    }
    for (const auto& s : result.scurves) {
      if (!isCentre(s)) appendScurve(out, s);
    }
  }
  if (result.fieldTable && !result.fieldTable->rows.empty()) appendFieldTable(out, *result.fieldTable);
  for (const auto& g : result.scurve2d) {
    out += fmt::format("\nBeyond the paper: the {} S-curve against the other axis' sub-pixel phase ('{}')\n",
                       imageAxis(g.scannedAxis), g.name);
    out += fmt::format("  {:<16} {:>10} {:>8} {:>9} {:>8} | {:>8} {:>8} | {:>8} {:>8} | 1-D\n", "scan",
                       "cross deg", "phase", "A px", "phi rad", "before", "own", "first", "improv.");
    for (const auto& r : g.rows) {
      out += fmt::format(
          "  {:<16} {:10.5f} {:8.3f} {:9.5f} {:+8.3f} | {:8.4f} {:8.4f} | {:8.4f} {:6.1f} % | {}\n", r.name,
          r.crossDeg, r.crossSubPixel, r.amplitudePx, r.phaseRad, r.stdBeforePx, r.stdAfterOwnModelPx,
          r.stdAfterFirstModelPx, r.improvementFirstModelPct, r.oneDimensionalHolds ? "holds" : "no");
    }
    out += "  " + g.assessment + "\n";
  }
  if (result.drift) {
    out += fmt::format("\nDrift of the reference position (outer {:.5f}, inner {:.5f} deg, {} revisits)\n",
                       result.drift->outerDeg, result.drift->innerDeg, result.drift->points.size());
    out += "  " + result.drift->assessment + "\n";
  }
  if (result.calibration) appendCalibration(out, *result.calibration);
  if (!result.notComputed.empty()) {
    out += "\nNot computed\n";
    for (const auto& n : result.notComputed) out += fmt::format("  - {}: {}\n", n.what, n.why);
  }
  return out;
}

}  // namespace sb::app
