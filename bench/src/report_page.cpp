#include "report_page.h"

#include <fmt/core.h>

#include <cmath>
#include <map>

#include "html_escape.h"
#include "paper_figures.h"

namespace sb::app::report {
namespace {

using nlohmann::json;

// The page's frame; the content's rules (kContentStyle) are also the web server's.
constexpr const char* kFrameStyle = R"css(
body { font-family: "DejaVu Sans", Arial, sans-serif; margin: 2em auto; max-width: 1250px;
       color: #111; background: #fff; line-height: 1.4; padding: 0 1em; }
@media print { body { max-width: none; } }
)css";

constexpr const char* kContentStyle = R"css(
h1 { font-size: 1.6em; border-bottom: 2px solid #0072b2; padding-bottom: .2em; }
h2 { font-size: 1.3em; margin-top: 2em; border-bottom: 1px solid #ccc; }
h3 { font-size: 1.1em; }
table { border-collapse: collapse; margin: .6em 0 1.2em; font-size: .92em; }
th, td { border: 1px solid #bbb; padding: .25em .6em; text-align: left; vertical-align: top; }
th { background: #eef3f8; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.paper, th.paper { background: #f6f1e6; }
.notice { border-left: 4px solid #e69f00; background: #fff8e6; padding: .5em 1em; }
.muted { color: #555; }
code, pre { font-family: "DejaVu Sans Mono", monospace; font-size: .9em; }
pre { background: #f6f6f6; padding: .6em; overflow-x: auto; white-space: pre-wrap; }
figure { margin: 1.2em 0 2em; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: .92em; color: #333; max-width: 60em; }
tr.error td { background: #fde8e4; }
tr.warning td { background: #fff6dd; }
@media print { figure { break-inside: avoid; } }
)css";

std::string esc(std::string_view text) {
  return htmlEscape(text);
}

bool has(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && !it->is_null();
}

// A number of the result, or a dash when the result does not have it.
std::string num(const json& j, const char* key, int decimals) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return "&ndash;";
  return fmt::format("{:.{}f}", it->get<double>(), decimals);
}
std::string num(double v, int decimals) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : std::string("&ndash;");
}

std::string text(const json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) return {};
  return it->is_string() ? it->get<std::string>() : it->dump();
}

std::string cell(const std::string& html, bool numeric = true) {
  return numeric ? "<td class=\"num\">" + html + "</td>" : "<td>" + html + "</td>";
}
std::string paperCell(const std::string& html) {
  return "<td class=\"num paper\">" + html + "</td>";
}

std::string row(std::string_view name, const std::string& valueHtml) {
  return fmt::format("<tr><th>{}</th><td>{}</td></tr>\n", esc(name), valueHtml);
}

void provenance(std::string& out, const ReportData& data) {
  const auto& s = data.summary.session;
  const auto& info = s.info;
  out += "<h2 id=\"provenance\">Session and provenance</h2>\n<table>\n";
  out += row("session", fmt::format("{}", s.id));
  out += row("status", esc(std::string(db::toString(s.status))) +
                           (s.statusReason.empty() ? std::string{} : " &ndash; " + esc(s.statusReason)));
  out += row("started (UTC)", esc(info.startedUtc));
  out += row("ended (UTC)", esc(s.endedUtc.value_or("-")));
  out += row("operator", esc(info.operatorName));
  out += row("notes", info.notes.empty() ? std::string("<span class=\"muted\">none</span>")
                                         : "<pre>" + esc(info.notes) + "</pre>");
  out += row("recorded with", esc(info.softwareVersion));
  out += row("turntable", "<code>" + esc(info.turntableIdn) + "</code>");
  out += row("star simulator", "<code>" + esc(info.starSimulatorIdn) + "</code>");
  out += row("sensor", fmt::format("{}, serial number <strong>{}</strong>, {} Hz, exposure {} &micro;s",
                                   esc(info.sensor.model), esc(info.sensor.serial), info.sensor.frameRateHz,
                                   info.sensor.exposureUs));
  out += row("campaign file", fmt::format("{} <span class=\"muted\">SHA-256</span> <code>{}</code>",
                                          esc(info.campaignFileName), esc(s.campaignSha256)));
  out += row("bench file",
             fmt::format("{} <span class=\"muted\">SHA-256</span> <code>{}</code>",
                         esc(info.benchFileName.empty() ? "(embedded simulated bench)" : info.benchFileName),
                         esc(s.benchSha256)));
  out += row("store", "<code>" + esc(data.storePath) + "</code>");
  const auto& c = data.summary;
  out +=
      row("measured",
          fmt::format("{} sequences, {} positions ({} complete, {} failed), {} samples, {} events",
                      c.sequences, c.positions, c.positionsComplete, c.positionsFailed, c.samples, c.events));
  out += "</table>\n";
  out += "<details><summary>Campaign file as stored</summary><pre>" + esc(info.campaignText) +
         "</pre></details>\n";
  out += "<details><summary>Bench file as stored</summary><pre>" +
         esc(info.benchText.empty() ? "(empty: a legacy session on the embedded bench)" : info.benchText) +
         "</pre></details>\n";
}

void analysisRun(std::string& out, const ReportData& data) {
  out += "<h2 id=\"analysis\">Analysis</h2>\n";
  if (data.analysedForReport) {
    out +=
        "<p class=\"notice\">This session has no stored analysis run: the analysis below was made for this "
        "report, with the default options, and was <strong>not stored</strong> "
        "(<code>starbench analyse SESSION --store</code> stores one).</p>\n";
  } else {
    out += fmt::format("<p>Analysis run {} of {} stored for this session (the newest), made {} by {}.</p>\n",
                       data.run.id, data.storedRuns, esc(data.run.createdUtc), esc(data.run.softwareVersion));
  }
  out += "<table><tr><th>option</th><th>value</th></tr>\n";
  for (const auto& item : data.options.items())
    out += fmt::format("<tr><td><code>{}</code></td><td>{}</td></tr>\n", esc(item.key()),
                       esc(item.value().is_string() ? item.value().get<std::string>() : item.value().dump()));
  out += "</table>\n";
  if (!data.run.modelSource.empty())
    out += "<p>Compensated with the model file <code>" + esc(data.run.modelSource) + "</code>.</p>\n";
  for (const auto& note : data.analysisNotes) out += "<p class=\"notice\">" + esc(note) + "</p>\n";
}

// The charts with where their image files are: "" beside the page, or a URL path ending in '/'.
struct Figures {
  const std::vector<Chart>& charts;
  std::string_view base;
};

void figure(std::string& out, const Chart& chart, std::string_view imageBase) {
  out += fmt::format(
      "<figure id=\"fig-{0}\"><h3>{1}</h3><a href=\"{5}{0}.svg\"><img src=\"{5}{0}.png\" width=\"{2}\" "
      "height=\"{3}\" "
      "alt=\"{1}\"></a>\n<figcaption>{4} <a href=\"{5}{0}.svg\">SVG</a></figcaption></figure>\n",
      esc(chart.stem), esc(chart.title), chart.widthPx, chart.heightPx, esc(chart.caption), esc(imageBase));
}

const Chart* chartOf(const std::vector<Chart>& charts, const std::string& stem) {
  for (const auto& c : charts) {
    if (c.stem == stem) return &c;
  }
  return nullptr;
}

void randomErrors(std::string& out, const json& result, const Figures& figures) {
  const auto list = result.value("random_error", json::array());
  if (list.empty()) return;
  out += "<h2 id=\"random\">Random error (section 4, item 2)</h2>\n";
  out +=
      "<table><tr><th>sequence</th><th>positions</th><th>x (px)</th><th>y (px)</th><th>Cram&eacute;r-Rao x "
      "(px)</th><th>Cram&eacute;r-Rao y (px)</th><th class=\"paper\">paper (px)</th></tr>\n";
  for (const auto& r : list) {
    out += "<tr>" + cell(esc(text(r, "name")), false) + cell(num(r, "positions", 0)) +
           cell(num(r, "x_px", 5)) + cell(num(r, "y_px", 5)) + cell(num(r, "crlb_x_px", 5)) +
           cell(num(r, "crlb_y_px", 5)) + paperCell(num(paper::kRandomErrorPx, 4)) + "</tr>\n";
  }
  out += "</table>\n";
  for (const auto& c : figures.charts) {
    if (c.stem.rfind("random-", 0) == 0) figure(out, c, figures.base);
  }
}

bool isCentre(const json& scan) {
  return std::abs(scan.value("outer_deg", 1.0)) < 1e-9 && std::abs(scan.value("inner_deg", 1.0)) < 1e-9;
}

void scurves(std::string& out, const ReportData& data, const Figures& figures) {
  const auto scans = data.result.value("sequences", json::array());
  if (scans.empty()) return;
  out += "<h2 id=\"scurves\">S-curves (section 4, item 3; Fig. 16 and 17)</h2>\n";
  out +=
      "<table><tr><th>scan</th><th>axis</th><th>positions</th><th>outer (deg)</th><th>inner (deg)</th>"
      "<th>field (deg)</th><th>A (px)</th><th>se A</th><th>&phi; (rad)</th><th>se &phi;</th>"
      "<th>&phi; eq. 16 (rad)</th><th>B (px)</th><th>std before (px)</th><th>std after (px)</th>"
      "<th>improvement</th></tr>\n";
  for (const auto& s : scans) {
    out += "<tr>" + cell(esc(text(s, "name")), false) + cell(esc(text(s, "axis")), false) +
           cell(num(s, "positions", 0)) + cell(num(s, "outer_deg", 5)) + cell(num(s, "inner_deg", 5)) +
           cell(num(s, "field_deg", 2)) + cell(num(s, "amplitude_px", 4)) +
           cell(num(s, "amplitude_se_px", 4)) + cell(num(s, "phase_rad", 3)) +
           cell(num(s, "phase_se_rad", 3)) + cell(num(s, "phase_eq16_rad", 3)) +
           cell(num(s, "offset_px", 4)) + cell(num(s, "std_before_px", 4)) + cell(num(s, "std_after_px", 4)) +
           cell(has(s, "improvement_pct") ? num(s, "improvement_pct", 1) + " %" : "&ndash;") + "</tr>\n";
    if (isCentre(s) && text(s, "axis") == "x") {
      out += "<tr>" + paperCell("paper, centre x") + paperCell("x") + paperCell("150") +
             paperCell("0.00000") + paperCell("0.00000") + paperCell("0.00") +
             paperCell(num(paper::kCentreAmplitudePx, 3)) + paperCell("&ndash;") + paperCell("&ndash;") +
             paperCell("&ndash;") + paperCell(num(paper::kCentrePhaseRad, 2)) + paperCell("&ndash;") +
             paperCell(num(paper::kCentreStdBeforePx, 3)) + paperCell(num(paper::kCentreStdAfterPx, 3)) +
             paperCell(num(paper::kCentreImprovementPct, 1) + " %") + "</tr>\n";
    }
  }
  out +=
      "</table>\n<p class=\"muted\">&phi;: referred to the estimated true position (&phi; &minus; 2&pi;B); "
      "&phi; eq. 16: the paper's form, referred to the true position (where the offset is known). "
      "Shaded rows: the paper's figures.</p>\n";
  for (const auto& s : scans) {
    if (!has(s, "fit_usable") || s.value("fit_usable", true)) continue;
    out += "<p class=\"notice\">Fit of '" + esc(text(s, "name")) +
           "' not usable: " + esc(text(s, "fit_note")) + "</p>\n";
  }
  for (const auto& c : figures.charts) {
    if (c.stem.rfind("scurve-", 0) == 0) figure(out, c, figures.base);
  }
  if (data.options.value("harmonics", 0) > 0) {
    out +=
        "<h3>Harmonic terms</h3><table><tr><th>scan</th><th>k</th><th>amplitude (px)</th><th>se (px)</th>"
        "<th>phase (rad)</th><th>se (rad)</th></tr>\n";
    for (const auto& s : scans) {
      for (const auto& h : s.value("harmonics", json::array())) {
        out += "<tr>" + cell(esc(text(s, "name")), false) + cell(num(h, "k", 0)) +
               cell(num(h, "amplitude_px", 5)) + cell(num(h, "amplitude_se_px", 5)) +
               cell(num(h, "phase_rad", 3)) + cell(num(h, "phase_se_rad", 3)) + "</tr>\n";
      }
    }
    out += "</table>\n";
  }
  if (const auto* c = chartOf(figures.charts, "harmonics")) figure(out, *c, figures.base);
}

const paper::FieldRow* paperRow(const json& r) {
  if (text(r, "axis") != "x" || std::abs(r.value("inner_deg", 1.0)) > 1e-9) return nullptr;
  for (const auto& p : paper::kTable2) {
    if (std::abs(p.outerDeg - r.value("outer_deg", -1.0)) < 1e-6) return &p;
  }
  return nullptr;
}

void fieldTable(std::string& out, const json& result, const Figures& figures) {
  const auto rows = result.value("field_table", json::array());
  if (rows.empty()) return;
  out += "<h2 id=\"table2\">Across the field (section 4, item 4; Table 2)</h2>\n";
  out +=
      "<table><tr><th>scan</th><th>axis</th><th>outer (deg)</th><th>inner (deg)</th><th>field (deg)</th>"
      "<th>std before (px)</th><th>after, centre model (px)</th><th>improvement</th>"
      "<th>after, own model (px)</th><th>improvement</th><th class=\"paper\">paper before</th>"
      "<th class=\"paper\">paper after</th><th class=\"paper\">paper improvement</th></tr>\n";
  for (const auto& r : rows) {
    const auto* p = paperRow(r);
    out += "<tr>" + cell(esc(text(r, "name")) + (r.value("centre", false) ? " (centre)" : ""), false) +
           cell(esc(text(r, "axis")), false) + cell(num(r, "outer_deg", 5)) + cell(num(r, "inner_deg", 5)) +
           cell(num(r, "field_deg", 2)) + cell(num(r, "std_before_px", 4)) +
           cell(num(r, "std_after_centre_model_px", 4)) +
           cell(has(r, "improvement_centre_model_pct") ? num(r, "improvement_centre_model_pct", 1) + " %"
                                                       : "&ndash;") +
           cell(num(r, "std_after_own_model_px", 4)) + cell(num(r, "improvement_own_model_pct", 1) + " %") +
           paperCell(p ? num(p->beforePx, 3) : "&ndash;") + paperCell(p ? num(p->afterPx, 3) : "&ndash;") +
           paperCell(p ? num(p->improvementPct, 1) + " %" : "&ndash;") + "</tr>\n";
  }
  out += "</table>\n";
  if (const auto* c = chartOf(figures.charts, "field-table")) figure(out, *c, figures.base);
}

void scurve2d(std::string& out, const json& result) {
  const auto groups = result.value("scurve_2d", json::array());
  if (groups.empty()) return;
  out += "<h2 id=\"scurve2d\">Beyond the paper: the S-curve against the other axis' sub-pixel phase</h2>\n";
  for (const auto& g : groups) {
    out += "<h3>" + esc(text(g, "name")) + " (along " + esc(text(g, "axis")) + ")</h3>\n";
    out +=
        "<table><tr><th>scan</th><th>cross (deg)</th><th>cross phase</th><th>A (px)</th><th>&phi; (rad)</th>"
        "<th>std before (px)</th><th>own model (px)</th><th>first model (px)</th><th>improvement</th>"
        "<th>1-D model holds</th></tr>\n";
    for (const auto& r : g.value("rows", json::array())) {
      out += "<tr>" + cell(esc(text(r, "name")), false) + cell(num(r, "cross_deg", 5)) +
             cell(num(r, "cross_subpixel", 3)) + cell(num(r, "amplitude_px", 4)) +
             cell(num(r, "phase_rad", 3)) + cell(num(r, "std_before_px", 4)) +
             cell(num(r, "std_after_own_model_px", 4)) + cell(num(r, "std_after_first_model_px", 4)) +
             cell(num(r, "improvement_first_model_pct", 1) + " %") +
             cell(r.value("one_dimensional_holds", false) ? "yes" : "no", false) + "</tr>\n";
    }
    out += "</table>\n<p>" + esc(text(g, "assessment")) + "</p>\n";
  }
}

void drift(std::string& out, const json& result) {
  if (!has(result, "drift")) return;
  const auto& d = result["drift"];
  out += "<h2 id=\"drift\">Drift of the reference position</h2>\n<table>\n";
  out += row("reference", fmt::format("outer {} deg, inner {} deg, {} revisits", num(d, "outer_deg", 5),
                                      num(d, "inner_deg", 5), num(d, "revisits", 0)));
  out += row("range", fmt::format("x {} px, y {} px", num(d, "range_x_px", 5), num(d, "range_y_px", 5)));
  out += row("slope", fmt::format("x {} px/h, y {} px/h", num(d, "slope_x_px_per_hour", 5),
                                  num(d, "slope_y_px_per_hour", 5)));
  out += row("assessment", esc(text(d, "assessment")));
  out += "</table>\n";
}

void calibration(std::string& out, const json& result, const Figures& figures) {
  if (!has(result, "calibration")) return;
  const auto& c = result["calibration"];
  out += "<h2 id=\"calibration\">Calibration and accuracy (section 5)</h2>\n";
  out += fmt::format(
      "<p>Grid '{}': {} positions used, {} missing; rms residual {} px (after compensation {} px), "
      "condition number {}.</p>\n",
      esc(text(c, "name")), num(c, "positions", 0), num(c, "positions_missing", 0),
      num(c, "rms_residual_px", 5), num(c, "rms_residual_after_px", 5), num(c, "condition_number", 0));
  out += "<table><tr><th>parameter</th><th>value</th><th>standard error</th><th>fitted</th></tr>\n";
  // Held by name: items() of a temporary would outlive it.
  const json parameters = c.value("parameters", json::object());
  for (const auto& item : parameters.items()) {
    const json& p = item.value();
    out += "<tr>" + cell("<code>" + esc(item.key()) + "</code>", false) + cell(num(p, "value", 6)) +
           cell(num(p, "se", 6)) + cell(p.value("fitted", false) ? "yes" : "held", false) + "</tr>\n";
  }
  out += "</table>\n";
  const json accuracy = c.value("accuracy_arcsec", json::object());
  const json improvement = c.value("improvement_pct", json::object());
  out +=
      "<h3>Single-star accuracy (1&sigma;, "
      "arcsec)</h3>\n<table><tr><th></th><th>x</th><th>y</th><th>total</th>"
      "<th class=\"paper\">paper x</th><th class=\"paper\">paper y</th><th class=\"paper\">paper "
      "total</th></tr>\n";
  const auto accuracyRow = [&](const char* label, const json& a, const paper::Accuracy& p, const char* unit,
                               int decimals) {
    out += fmt::format("<tr><th>{}</th>", label) + cell(num(a, "x", decimals) + unit) +
           cell(num(a, "y", decimals) + unit) + cell(num(a, "total", decimals) + unit) +
           paperCell(num(p.xArcsec, 1) + unit) + paperCell(num(p.yArcsec, 1) + unit) +
           paperCell(num(p.totalArcsec, 1) + unit) + "</tr>\n";
  };
  accuracyRow("before compensation", accuracy.value("before", json::object()), paper::kAccuracyBefore, "", 3);
  accuracyRow("after compensation", accuracy.value("after", json::object()), paper::kAccuracyAfter, "", 3);
  accuracyRow("improvement", improvement, paper::kAccuracyImprovementPct, " %", 1);
  out += "</table>\n";
  if (has(c, "model_source"))
    out += "<p class=\"muted\">Compensated with: " + esc(text(c, "model_source")) + "</p>\n";
  if (const auto* chart = chartOf(figures.charts, "calibration-residuals")) figure(out, *chart, figures.base);
}

void notComputed(std::string& out, const json& result) {
  const auto list = result.value("not_computed", json::array());
  if (list.empty()) return;
  out += "<h2 id=\"not-computed\">Not computed</h2>\n<ul>\n";
  for (const auto& n : list)
    out += "<li><strong>" + esc(text(n, "what")) + "</strong>: " + esc(text(n, "why")) + "</li>\n";
  out += "</ul>\n";
}

void events(std::string& out, const ReportData& data) {
  if (data.eventsNotOffered) {
    out += fmt::format("<h2 id=\"events\">Events ({})</h2>\n", data.summary.events);
    out += fmt::format(
        "<p class=\"notice\">The session has {} events; <code>{}</code> does not offer them to this report "
        "yet (the session's store file does).</p>\n",
        data.summary.events, esc(data.storePath));
    return;
  }
  out += fmt::format("<h2 id=\"events\">Events ({})</h2>\n", data.events.size());
  if (data.events.empty()) {
    out += "<p class=\"muted\">No events were recorded.</p>\n";
    return;
  }
  const std::int64_t t0 = data.events.front().event.hostTimeNs;
  out +=
      "<table><tr><th>time (s)</th><th>severity</th><th>kind</th><th>device</th><th>message</th>"
      "<th>action</th><th>position</th></tr>\n";
  for (const auto& e : data.events) {
    const auto severity = std::string(db::toString(e.event.severity));
    out += fmt::format("<tr class=\"{}\">", esc(severity)) +
           cell(fmt::format("{:.3f}", static_cast<double>(e.event.hostTimeNs - t0) * 1e-9)) +
           cell(esc(severity), false) + cell(esc(e.event.kind), false) + cell(esc(e.event.device), false) +
           cell(esc(e.event.message), false) + cell(esc(std::string(db::toString(e.event.action))), false) +
           cell(e.positionId ? fmt::format("{}", *e.positionId) : std::string("&ndash;")) + "</tr>\n";
  }
  out += "</table>\n<p class=\"muted\">Time from the first event, on the host clock of the run.</p>\n";
}

}  // namespace

std::string_view reportContentStyle() {
  return kContentStyle;
}

std::string reportBodyHtml(const ReportData& data, const std::vector<Chart>& charts,
                           std::string_view imageBase) {
  const Figures figures{charts, imageBase};
  const auto& s = data.summary.session;
  std::string out;
  out += fmt::format("<h1>Test report: session {} &ndash; {}</h1>\n", s.id, esc(s.info.campaignFileName));
  out += fmt::format(
      "<p class=\"muted\">Sensor {} serial {}; made {} by {} from the store <code>{}</code>.</p>\n",
      esc(s.info.sensor.model), esc(s.info.sensor.serial), esc(data.generatedUtc), esc(data.softwareVersion),
      esc(data.storePath));
  // Only the sections this session has.
  std::string contents = "<a href=\"#provenance\">provenance</a> &middot; <a href=\"#analysis\">analysis</a>";
  const auto link = [&](const char* key, const char* anchor, const char* name) {
    if (has(data.result, key) && !data.result[key].empty())
      contents += fmt::format(" &middot; <a href=\"#{}\">{}</a>", anchor, name);
  };
  link("random_error", "random", "random error");
  link("sequences", "scurves", "S-curves");
  link("field_table", "table2", "Table 2");
  link("calibration", "calibration", "calibration");
  contents += " &middot; <a href=\"#events\">events</a>";
  out +=
      "<p>Contents: " + contents + ". Shaded cells are the paper's figures (Wei, Xu &amp; Zhang 2013).</p>\n";
  provenance(out, data);
  analysisRun(out, data);
  randomErrors(out, data.result, figures);
  scurves(out, data, figures);
  fieldTable(out, data.result, figures);
  scurve2d(out, data.result);
  drift(out, data.result);
  calibration(out, data.result, figures);
  notComputed(out, data.result);
  events(out, data);
  return out;
}

ReportPage buildReportPage(const ReportData& data, const std::vector<Chart>& charts) {
  ReportPage page;
  const auto& s = data.summary.session;
  std::string& out = page.html;
  out += "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n";
  // No icon to fetch: served, a browser would ask the server for /favicon.ico.
  out += "<link rel=\"icon\" href=\"data:,\">\n";
  out += fmt::format("<title>starbench test report: session {} ({})</title>\n", s.id,
                     esc(s.info.campaignFileName));
  out += "<style>" + reportStyleSheet() + "</style>\n</head>\n<body>\n";
  out += reportBodyHtml(data, charts, "");
  out += "</body>\n</html>\n";
  for (const auto& c : charts) {
    page.imageFiles.push_back(c.stem + ".png");
    page.imageFiles.push_back(c.stem + ".svg");
  }
  return page;
}

std::string reportStyleSheet() {
  return std::string(kFrameStyle) + kContentStyle;
}

}  // namespace sb::app::report
