#include "report_figures.h"

#include <fmt/core.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>

#include "paper_figures.h"

namespace sb::app::report {
namespace {

using nlohmann::json;

constexpr std::array<Colour, 6> kCycle{Colour::Blue,   Colour::Orange, Colour::Green,
                                       Colour::Purple, Colour::Brown,  Colour::Red};

double number(const json& j, const char* key) {
  const auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : std::nan("");
}

const db::SequenceSummary* sequenceByOrdinal(const ReportData& data, std::int64_t ordinal) {
  for (const auto& s : data.sequences) {
    if (s.sequence.info.ordinal == ordinal) return &s;
  }
  return nullptr;
}

Series series(std::string label, Series::Style style, Colour colour) {
  Series s;
  s.label = std::move(label);
  s.style = style;
  s.colour = colour;
  return s;
}

Chart scurveChart(const ReportData& data, const json& scan) {
  const std::string name = scan.value("name", std::string{});
  const std::string axis = scan.value("axis", std::string{"x"});
  const auto* sequence = sequenceByOrdinal(data, scan.value("sequence", std::int64_t{-1}));
  std::vector<db::ScurvePointRow> points;
  if (sequence != nullptr) {
    for (const auto& p : data.points.scurve) {
      if (p.sequenceId == sequence->sequence.id) points.push_back(p);
    }
  }
  std::sort(points.begin(), points.end(), [](const auto& a, const auto& b) { return a.truePx < b.truePx; });

  Chart chart;
  chart.stem = fmt::format("scurve-{}", fileStem(name));
  chart.title = fmt::format("S-curve of scan '{}' (along {})", name, axis);
  chart.heightPx = 1000;
  const std::string xLabel = fmt::format("true position {} (px)", axis);

  Panel error;
  error.title =
      fmt::format("Before compensation: A = {:.4f} px, phi = {:+.3f} rad, std {:.4f} px",
                  number(scan, "amplitude_px"), number(scan, "phase_rad"), number(scan, "std_before_px"));
  error.xLabel = xLabel;
  error.yLabel = "centroid error (px)";
  auto measured = series("measured - true", Series::Style::Points, Colour::Blue);
  auto fitted = series(data.options.value("harmonics", 0) > 0 ? "fitted harmonics" : "fitted sine (eq. 16)",
                       Series::Style::Line, Colour::Orange);
  Panel after;
  after.title = scan.contains("std_after_px")
                    ? fmt::format("Residual after compensation: std {:.4f} px ({:.1f} % better)",
                                  number(scan, "std_after_px"), number(scan, "improvement_pct"))
                    : std::string("Residual after compensation: not compensated");
  after.xLabel = xLabel;
  after.yLabel = "residual error (px)";
  auto compensated = series("compensated - true", Series::Style::Points, Colour::Green);
  auto given = series("with the given model", Series::Style::Points, Colour::Purple);
  for (const auto& p : points) {
    measured.x.push_back(p.truePx);
    measured.y.push_back(p.errorPx);
    fitted.x.push_back(p.truePx);
    fitted.y.push_back(p.fittedPx);
    compensated.x.push_back(p.truePx);
    compensated.y.push_back(p.compensatedErrorPx);
    if (p.compensatedGivenModelErrorPx) {
      given.x.push_back(p.truePx);
      given.y.push_back(*p.compensatedGivenModelErrorPx);
    }
  }
  // Both panels on one error scale, so that the residual is seen against the error it is left of.
  double extent = 0.0;
  for (const auto* s : {&measured, &fitted, &compensated, &given}) {
    for (double v : s->y) extent = std::max(extent, std::abs(v));
  }
  if (extent > 0.0) {
    for (auto* panel : {&error, &after}) {
      panel->yMin = -1.15 * extent;
      panel->yMax = 1.15 * extent;
    }
  }
  auto zero = series("", Series::Style::Dashed, Colour::Grey);
  if (!points.empty()) {
    zero.x = {points.front().truePx, points.back().truePx};
    zero.y = {0.0, 0.0};
  }
  error.series = {zero, measured, fitted};
  after.series = {zero, compensated};
  if (!given.x.empty()) after.series.push_back(given);
  chart.panels = {error, after};
  chart.caption = fmt::format(
      "{} positions. Top: the S-curve error (measured centroid minus true position) with the fitted model "
      "(the paper's Fig. 16). Bottom: what is left after subtracting the model (Fig. 17). Both panels share "
      "one error scale.",
      points.size());
  return chart;
}

Chart harmonicsChart(const json& scans) {
  Chart chart;
  chart.stem = "harmonics";
  chart.title = "Harmonic amplitudes of the S-curve fits";
  Panel panel;
  panel.title = "Amplitude per harmonic order, with its standard error";
  panel.xLabel = "scan";
  panel.yLabel = "amplitude (px)";
  panel.yFromZero = true;
  int maxOrder = 1;
  for (const auto& scan : scans) {
    for (const auto& h : scan.value("harmonics", json::array()))
      maxOrder = std::max(maxOrder, h.value("k", 1));
  }
  const double groupWidth = 0.8;
  const double barWidth = groupWidth / maxOrder;
  std::vector<Series> bars;
  for (int k = 1; k <= maxOrder; ++k) {
    auto s = series(fmt::format("k = {}", k), Series::Style::Bars,
                    kCycle[static_cast<std::size_t>(k - 1) % kCycle.size()]);
    s.barWidth = barWidth * 0.9;
    bars.push_back(std::move(s));
  }
  if (maxOrder == 1) panel.title = "Sine amplitude (eq. 16) of each scan, with its standard error";
  auto paperCentre = series("paper, centre x", Series::Style::OpenPoints, Colour::Black);
  double index = 0.0;
  for (const auto& scan : scans) {
    panel.xTicks.emplace_back(index, scan.value("name", std::string{}));
    if (scan.value("axis", std::string{}) == "x" && std::abs(scan.value("outer_deg", 1.0)) < 1e-9 &&
        std::abs(scan.value("inner_deg", 1.0)) < 1e-9) {
      paperCentre.x.push_back(index - groupWidth / 2 + barWidth / 2);
      paperCentre.y.push_back(paper::kCentreAmplitudePx);
    }
    for (const auto& h : scan.value("harmonics", json::array())) {
      const int k = h.value("k", 1);
      if (k < 1 || k > maxOrder) continue;
      auto& s = bars[static_cast<std::size_t>(k - 1)];
      s.x.push_back(index - groupWidth / 2 + barWidth * (k - 0.5));
      s.y.push_back(number(h, "amplitude_px"));
      const double se = number(h, "amplitude_se_px");
      s.yError.push_back(std::isfinite(se) ? se : 0.0);
    }
    index += 1.0;
  }
  panel.xMin = -0.6;
  panel.xMax = index - 0.4;
  panel.series = std::move(bars);
  if (!paperCentre.x.empty()) panel.series.push_back(paperCentre);
  chart.panels = {panel};
  chart.caption =
      "The amplitude of each fitted harmonic (k = 1 is the sine of eq. 16) per scan; the whiskers are one "
      "standard error either side. The paper's centre x scan: A = 0.062 px.";
  return chart;
}

Chart fieldChart(const json& rows) {
  Chart chart;
  chart.stem = "field-table";
  chart.title = "Table 2 as a chart: S-curve error across the field";
  std::map<std::string, std::vector<json>> byAxis;
  for (const auto& r : rows) byAxis[r.value("axis", std::string{"x"})].push_back(r);
  // One field axis for every panel, from the centre to the widest scan or the paper's last row, so
  // that the axes compare at a glance (a y panel of the centre scan alone is not stretched over a
  // degree of its own).
  double widest = paper::kTable2.back().outerDeg;
  for (const auto& r : rows) {
    const double field = number(r, "field_deg");
    if (std::isfinite(field)) widest = std::max(widest, field);
  }
  for (auto& [axis, list] : byAxis) {
    std::sort(list.begin(), list.end(),
              [](const json& a, const json& b) { return number(a, "field_deg") < number(b, "field_deg"); });
    Panel panel;
    panel.title =
        list.size() == 1
            ? fmt::format("Scans along {} (the centre scan only): std before and after compensation", axis)
            : fmt::format("Scans along {}: std before and after compensation", axis);
    panel.xLabel = "field angle (deg)";
    panel.yLabel = "std of the S-curve error (px)";
    panel.yFromZero = true;
    auto before = series("before", Series::Style::Line, Colour::Blue);
    auto centre = series("after, centre model", Series::Style::Line, Colour::Green);
    auto own = series("after, own model", Series::Style::Dashed, Colour::Orange);
    for (const auto& r : list) {
      const double field = number(r, "field_deg");
      before.x.push_back(field);
      before.y.push_back(number(r, "std_before_px"));
      own.x.push_back(field);
      own.y.push_back(number(r, "std_after_own_model_px"));
      if (r.contains("std_after_centre_model_px")) {
        centre.x.push_back(field);
        centre.y.push_back(number(r, "std_after_centre_model_px"));
      }
    }
    auto beforeMarks = before;
    beforeMarks.label.clear();
    beforeMarks.style = Series::Style::Points;
    auto centreMarks = centre;
    centreMarks.label.clear();
    centreMarks.style = Series::Style::Points;
    auto ownMarks = own;
    ownMarks.label.clear();
    ownMarks.style = Series::Style::Points;
    panel.series = {before, beforeMarks, centre, centreMarks, own, ownMarks};
    panel.xMin = -0.05 * widest;
    panel.xMax = 1.05 * widest;
    if (axis == "x") {
      auto paperBefore = series("paper, before", Series::Style::OpenPoints, Colour::Blue);
      auto paperAfter = series("paper, after", Series::Style::OpenPoints, Colour::Green);
      for (const auto& p : paper::kTable2) {
        paperBefore.x.push_back(p.outerDeg);
        paperBefore.y.push_back(p.beforePx);
        paperAfter.x.push_back(p.outerDeg);
        paperAfter.y.push_back(p.afterPx);
      }
      panel.series.push_back(paperBefore);
      panel.series.push_back(paperAfter);
    }
    chart.panels.push_back(std::move(panel));
  }
  if (chart.panels.size() > 1) chart.heightPx = 1000;
  chart.caption =
      "The std of each scan's S-curve error before compensation, after compensating with the centre scan's "
      "model of its axis and with the scan's own model. Hollow markers: the paper's Table 2 (scans along x, "
      "inner frame at 0; its field angle is the outer frame's).";
  return chart;
}

Chart randomChart(const ReportData& data, const json& entry) {
  const std::string name = entry.value("name", std::string{});
  Chart chart;
  chart.stem = fmt::format("random-{}", fileStem(name));
  chart.title = fmt::format("Random error per position ('{}')", name);
  Panel panel;
  panel.title =
      fmt::format("Std of each position's centroids: mean x {:.4f} px, y {:.4f} px (paper {:.4f} px)",
                  number(entry, "x_px"), number(entry, "y_px"), paper::kRandomErrorPx);
  panel.xLabel = "position (order in the sequence)";
  panel.yLabel = "std of the centroids (px)";
  panel.yFromZero = true;
  auto x = series("x", Series::Style::Points, Colour::Blue);
  auto y = series("y", Series::Style::Points, Colour::Orange);
  if (const auto* sequence = sequenceByOrdinal(data, entry.value("sequence", std::int64_t{-1}))) {
    for (const auto& p : sequence->positions) {
      if (p.position.record.status != db::PositionStatus::Complete || p.stats.count < 2) continue;
      const auto ordinal = static_cast<double>(p.position.record.ordinal);
      x.x.push_back(ordinal);
      x.y.push_back(p.stats.stdXPx);
      y.x.push_back(ordinal);
      y.y.push_back(p.stats.stdYPx);
    }
  }
  double first = 0.0;
  double last = 1.0;
  if (!x.x.empty()) {
    first = x.x.front();
    last = std::max(x.x.back(), first + 1.0);
  }
  const auto level = [&](std::string label, Series::Style style, Colour colour, double value) {
    auto s = series(std::move(label), style, colour);
    s.x = {first, last};
    s.y = {value, value};
    return s;
  };
  panel.series = {x, y, level("mean x", Series::Style::Line, Colour::Blue, number(entry, "x_px")),
                  level("mean y", Series::Style::Line, Colour::Orange, number(entry, "y_px")),
                  level("paper, mean", Series::Style::Dashed, Colour::Grey, paper::kRandomErrorPx)};
  if (entry.contains("crlb_x_px")) {
    panel.series.push_back(
        level("Cramer-Rao bound x", Series::Style::Dashed, Colour::Purple, number(entry, "crlb_x_px")));
    panel.series.push_back(
        level("Cramer-Rao bound y", Series::Style::Dashed, Colour::Red, number(entry, "crlb_y_px")));
  }
  panel.xMin = first - 0.5;
  panel.xMax = last + 0.5;
  chart.panels = {panel};
  chart.caption = fmt::format(
      "{} positions. The std of the centroids at each position, x and y; the lines are the means over the "
      "positions (the random error of section 4, item 2), the paper's 0.0036 px and, for a simulated sensor, "
      "the Cramer-Rao bound of its photometry.",
      x.x.size());
  return chart;
}

Chart vectorChart(const ReportData& data, const json& calibration) {
  Chart chart;
  chart.stem = "calibration-residuals";
  chart.title =
      fmt::format("Calibration residuals over the field ('{}')", calibration.value("name", std::string{}));
  chart.widthPx = 1400;
  chart.heightPx = 760;
  chart.columns = 2;
  const auto& grid = data.points.grid;
  double largest = 0.0;
  std::vector<double> outer;
  std::vector<double> inner;
  for (const auto& g : grid) {
    largest = std::max(largest, std::hypot(g.residualXPx, g.residualYPx));
    if (g.residualAfterXPx && g.residualAfterYPx)
      largest = std::max(largest, std::hypot(*g.residualAfterXPx, *g.residualAfterYPx));
    outer.push_back(g.outerDeg);
    inner.push_back(g.innerDeg);
  }
  // The grid step: the smallest spacing of distinct angles along either axis.
  double step = 0.0;
  for (auto* values : {&outer, &inner}) {
    std::sort(values->begin(), values->end());
    for (std::size_t i = 1; i < values->size(); ++i) {
      const double d = (*values)[i] - (*values)[i - 1];
      if (d > 1e-9 && (step == 0.0 || d < step)) step = d;
    }
  }
  if (step == 0.0) step = 1.0;
  const double scale = largest > 0.0 ? 0.9 * step / largest : 1.0;  // deg of the map per px of residual
  double xMin = 0.0, xMax = 0.0, yMin = 0.0, yMax = 0.0;
  if (!outer.empty()) {
    xMin = outer.front() - step;
    xMax = outer.back() + step;
    yMin = inner.front() - step;
    yMax = inner.back() + step;
  }
  const auto panelFor = [&](bool afterCompensation) {
    Panel panel;
    panel.xLabel = "outer frame (deg)";
    panel.yLabel = "inner frame (deg)";
    panel.equalAspect = true;
    panel.xMin = xMin;
    panel.xMax = xMax;
    panel.yMin = yMin;
    panel.yMax = yMax;
    auto sites = series("", Series::Style::Points, Colour::Grey);
    auto arrows = series(afterCompensation ? "residual after" : "residual before", Series::Style::Arrows,
                         afterCompensation ? Colour::Green : Colour::Blue);
    arrows.arrowScale = scale;
    double sumSquares = 0.0;
    std::size_t n = 0;
    for (const auto& g : grid) {
      sites.x.push_back(g.outerDeg);
      sites.y.push_back(g.innerDeg);
      const std::optional<double> dx = afterCompensation ? g.residualAfterXPx : g.residualXPx;
      const std::optional<double> dy = afterCompensation ? g.residualAfterYPx : g.residualYPx;
      if (!dx || !dy) continue;
      arrows.x.push_back(g.outerDeg);
      arrows.y.push_back(g.innerDeg);
      arrows.dx.push_back(*dx);
      arrows.dy.push_back(*dy);
      sumSquares += *dx * *dx + *dy * *dy;
      ++n;
    }
    const double rms = n > 0 ? std::sqrt(sumSquares / static_cast<double>(n)) : 0.0;
    panel.title =
        n > 0 ? fmt::format("{} compensation: rms {:.4f} px", afterCompensation ? "After" : "Before", rms)
              : fmt::format("{} compensation: not computed", afterCompensation ? "After" : "Before");
    panel.series = {sites, arrows};
    panel.note = fmt::format("arrow scale: 1 deg on the map = {:.3f} px", 1.0 / scale);
    return panel;
  };
  chart.panels = {panelFor(false), panelFor(true)};
  chart.caption =
      "The calibration's residual (measured minus calibrated image position) at each grid position, before "
      "and after compensating every centroid with the centre S-curve models; both maps share one arrow "
      "scale.";
  return chart;
}

}  // namespace

std::string fileStem(const std::string& name) {
  std::string out;
  for (char c : name) {
    const bool keep =
        (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' || c == '_';
    out += keep ? c : '_';
  }
  return out.empty() ? std::string("unnamed") : out;
}

std::vector<Chart> reportCharts(const ReportData& data) {
  std::vector<Chart> charts;
  const json scans = data.result.value("sequences", json::array());
  for (const auto& scan : scans) charts.push_back(scurveChart(data, scan));
  if (!scans.empty()) charts.push_back(harmonicsChart(scans));
  if (const auto it = data.result.find("field_table"); it != data.result.end() && !it->empty())
    charts.push_back(fieldChart(*it));
  for (const auto& entry : data.result.value("random_error", json::array()))
    charts.push_back(randomChart(data, entry));
  if (const auto it = data.result.find("calibration"); it != data.result.end() && !data.points.grid.empty())
    charts.push_back(vectorChart(data, *it));
  // Two scans of one name would write one file: the later ones are numbered.
  std::map<std::string, int> seen;
  for (auto& c : charts) {
    if (const int n = seen[c.stem]++; n > 0) c.stem += fmt::format("-{}", n + 1);
  }
  return charts;
}

}  // namespace sb::app::report
