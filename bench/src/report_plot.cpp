#include "report_plot.h"

#include <fmt/core.h>
#include <plplot/plstream.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace sb::app::report {
namespace {

// cmap0 indices of the palette; 0 is the background.
constexpr int kWhite = 0;
constexpr int kBlack = 1;
constexpr int kGridGrey = 9;

struct Rgb {
  int r, g, b;
};
// Index i + 1 holds Colour(i): Okabe-Ito's colour-blind-safe hues, which also stay apart in grey.
constexpr Rgb kPalette[] = {{0, 0, 0},    {0, 114, 178},   {230, 159, 0}, {0, 158, 115},
                            {213, 94, 0}, {204, 121, 167}, {140, 86, 50}, {120, 120, 120}};

int colourIndex(Colour c) {
  return 1 + static_cast<int>(c);
}

// PLplot reads '#' as the start of an escape sequence.
std::string plotText(const std::string& text) {
  std::string out;
  for (char c : text) {
    out += c;
    if (c == '#') out += '#';
  }
  return out;
}

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return lo > hi; }
};

// The window of a panel: given limits, else the data's with 5 % margins.
void panelWindow(const Panel& panel, double& x0, double& x1, double& y0, double& y1) {
  Range xr;
  Range yr;
  for (const auto& s : panel.series) {
    for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
      const double half = s.style == Series::Style::Bars ? s.barWidth / 2 : 0.0;
      xr.add(s.x[i] - half);
      xr.add(s.x[i] + half);
      const double err = i < s.yError.size() ? s.yError[i] : 0.0;
      yr.add(s.y[i] + err);
      yr.add(s.y[i] - err);
      if (s.style == Series::Style::Arrows && i < s.dx.size() && i < s.dy.size()) {
        xr.add(s.x[i] + s.dx[i] * s.arrowScale);
        yr.add(s.y[i] + s.dy[i] * s.arrowScale);
      }
    }
  }
  if (panel.yFromZero) yr.add(0.0);
  if (xr.empty()) xr = {0.0, 1.0};
  if (yr.empty()) yr = {0.0, 1.0};
  const auto widen = [](Range& r) {
    const double span = r.hi - r.lo;
    const double pad = span > 0.0 ? 0.05 * span : std::max(std::abs(r.hi) * 0.1, 1e-3);
    r.lo -= pad;
    r.hi += pad;
  };
  widen(xr);
  const bool zeroFloor = panel.yFromZero && yr.lo >= 0.0;
  widen(yr);
  if (zeroFloor) yr.lo = 0.0;
  x0 = panel.xMin.value_or(xr.lo);
  x1 = panel.xMax.value_or(xr.hi);
  y0 = panel.yMin.value_or(yr.lo);
  y1 = panel.yMax.value_or(yr.hi);
}

// Character heights relative to PLplot's default (about 1/45 of a 1200 x 800 figure's height).
constexpr double kTextScale = 0.8;
constexpr double kTitleScale = 0.9;
constexpr double kSymbolScale = 0.6;

void drawSymbols(plstream& pls, const Series& s, const char* glyph) {
  for (std::size_t i = 0; i < s.x.size() && i < s.y.size(); ++i) {
    PLFLT x = s.x[i];
    PLFLT y = s.y[i];
    pls.string(1, &x, &y, glyph);
  }
}

constexpr const char* kDot = "\u25CF";     // filled circle
constexpr const char* kCircle = "\u25CB";  // open circle

void drawSeries(plstream& pls, const Series& s) {
  const auto n = static_cast<PLINT>(std::min(s.x.size(), s.y.size()));
  pls.col0(colourIndex(s.colour));
  pls.lsty(1);
  pls.width(3.0);
  switch (s.style) {
    case Series::Style::Points:
      pls.schr(0, kSymbolScale);
      drawSymbols(pls, s, kDot);
      pls.schr(0, kTextScale);
      break;
    case Series::Style::OpenPoints:
      pls.schr(0, 1.6 * kSymbolScale);
      drawSymbols(pls, s, kCircle);
      pls.schr(0, kTextScale);
      break;
    case Series::Style::Dashed:
      pls.lsty(2);
      [[fallthrough]];
    case Series::Style::Line:
      if (n > 1) pls.line(n, s.x.data(), s.y.data());
      pls.lsty(1);
      break;
    case Series::Style::Bars:
      for (PLINT i = 0; i < n; ++i) {
        const double h = s.barWidth / 2;
        const auto u = static_cast<std::size_t>(i);
        PLFLT bx[4] = {s.x[u] - h, s.x[u] - h, s.x[u] + h, s.x[u] + h};
        PLFLT by[4] = {0.0, s.y[u], s.y[u], 0.0};
        pls.col0(colourIndex(s.colour));
        pls.fill(4, bx, by);
        if (u < s.yError.size() && s.yError[u] > 0.0) {
          pls.col0(kBlack);
          PLFLT ex = s.x[u];
          PLFLT lo = s.y[u] - s.yError[u];
          PLFLT hi = s.y[u] + s.yError[u];
          pls.width(1.5);
          pls.erry(1, &ex, &lo, &hi);
          pls.width(2.0);
        }
      }
      break;
    case Series::Style::Arrows:
      for (std::size_t i = 0; i < s.x.size() && i < s.dx.size() && i < s.dy.size(); ++i) {
        const double x0 = s.x[i];
        const double y0 = s.y[i];
        const double ux = s.dx[i] * s.arrowScale;
        const double uy = s.dy[i] * s.arrowScale;
        const double length = std::hypot(ux, uy);
        if (!(length > 0.0)) continue;
        const double x1 = x0 + ux;
        const double y1 = y0 + uy;
        pls.join(x0, y0, x1, y1);
        // A head of a quarter of the shaft, 25 degrees either side.
        const double head = 0.28 * length;
        const double angle = std::atan2(uy, ux);
        for (double side : {-1.0, 1.0}) {
          const double a = angle + M_PI - side * 0.44;
          pls.join(x1, y1, x1 + head * std::cos(a), y1 + head * std::sin(a));
        }
      }
      break;
  }
  pls.col0(kBlack);
}

// The legend in its own viewport at (x0..x1, y0..y1) of the page: one entry a line.
void drawLegend(plstream& pls, const Panel& panel, double x0, double x1, double y0, double y1) {
  std::vector<const Series*> entries;
  for (const auto& s : panel.series) {
    if (!s.label.empty()) entries.push_back(&s);
  }
  pls.vpor(x0, x1, y0, y1);
  pls.wind(0.0, 1.0, 0.0, 1.0);
  const double line = 0.09;
  double y = 0.95;
  for (const auto* s : entries) {
    Series sample = *s;
    sample.label.clear();
    sample.x = {0.02, 0.16};
    sample.y = {y, y};
    if (s->style == Series::Style::Points || s->style == Series::Style::OpenPoints) {
      sample.x = {0.09};
      sample.y = {y};
    } else if (s->style == Series::Style::Bars) {
      sample.x = {0.09};
      sample.y = {y + 0.02};
      sample.barWidth = 0.1;
      sample.yError.clear();
      PLFLT bx[4] = {0.04, 0.04, 0.14, 0.14};
      PLFLT by[4] = {y - 0.02, y + 0.02, y + 0.02, y - 0.02};
      pls.col0(colourIndex(s->colour));
      pls.fill(4, bx, by);
      pls.col0(kBlack);
      sample.x.clear();
      sample.y.clear();
    } else if (s->style == Series::Style::Arrows) {
      sample.x = {0.02};
      sample.y = {y};
      sample.dx = {0.14};
      sample.dy = {0.0};
      sample.arrowScale = 1.0;
    }
    drawSeries(pls, sample);
    pls.col0(kBlack);
    pls.ptex(0.2, y, 1.0, 0.0, 0.0, plotText(s->label).c_str());
    y -= line;
  }
}

bool hasLegend(const Panel& panel) {
  int labelled = 0;
  for (const auto& s : panel.series) labelled += s.label.empty() ? 0 : 1;
  return labelled > 1;
}

// withLegend: the chart reserves a legend column in every panel, so that panels stacked in a
// column share their x extent.
void drawPanel(plstream& pls, const Panel& panel, bool withLegend, double x0, double x1, double y0, double y1,
               double widthPx, double heightPx) {
  const double width = x1 - x0;
  const double legendWidth = withLegend ? 0.25 * width : 0.0;
  // Margins in text lines (about 22 px each at the report's text size) rather than fractions,
  // so that the labels fit a short panel as well as a tall one.
  const double line = 22.0 / heightPx;
  const double vx0 = x0 + std::max(0.1 * width, 110.0 / widthPx);
  const double vx1 = x1 - 0.03 * width - legendWidth;
  const double vy0 = y0 + (panel.note.empty() ? 4.0 : 5.5) * line;
  const double vy1 = y1 - 2.6 * line;
  double wx0, wx1, wy0, wy1;
  panelWindow(panel, wx0, wx1, wy0, wy1);
  if (panel.equalAspect) {
    // One unit as long on both axes: the box narrowed or lowered to fit, kept at the left and top
    // edges so that the axis labels keep their room (plvpas would centre it).
    const double unitsAspect = (wy1 - wy0) / (wx1 - wx0);
    const double boxW = (vx1 - vx0) * widthPx;
    const double boxH = (vy1 - vy0) * heightPx;
    if (boxH / boxW > unitsAspect) {
      pls.vpor(vx0, vx1, vy1 - boxW * unitsAspect / heightPx, vy1);
    } else {
      pls.vpor(vx0, vx0 + boxH / unitsAspect / widthPx, vy0, vy1);
    }
  } else {
    pls.vpor(vx0, vx1, vy0, vy1);
  }
  pls.wind(wx0, wx1, wy0, wy1);
  // Grid lines first, light, under the data; then the frame and numbers in black.
  pls.col0(kGridGrey);
  pls.width(1.0);
  pls.box(panel.xTicks.empty() ? "g" : "", 0.0, 0, "g", 0.0, 0);
  for (const auto& s : panel.series) drawSeries(pls, s);
  pls.col0(kBlack);
  pls.width(1.5);
  // "f": fixed-point numbers, never a separate "(x10^-2)" that collides with the title.
  pls.box(panel.xTicks.empty() ? "bcfnst" : "bc", 0.0, 0, "bcfnstv", 0.0, 0);
  for (const auto& [x, label] : panel.xTicks) {
    pls.mtex("b", 1.6, (x - wx0) / (wx1 - wx0), 0.5, plotText(label).c_str());
  }
  pls.mtex("b", 3.0, 0.5, 0.5, plotText(panel.xLabel).c_str());
  pls.mtex("l", 5.2, 0.5, 0.5, plotText(panel.yLabel).c_str());
  pls.schr(0, kTitleScale);
  pls.mtex("t", 1.0, 0.0, 0.0, plotText(panel.title).c_str());
  pls.schr(0, kTextScale);
  if (!panel.note.empty()) pls.mtex("b", 4.6, 0.0, 0.0, plotText(panel.note).c_str());
  if (legendWidth > 0.0 && hasLegend(panel))
    drawLegend(pls, panel, x1 - legendWidth, x1 - 0.01 * width, vy0, vy1);
}

}  // namespace

const char* extension(ImageFormat format) {
  return format == ImageFormat::Png ? "png" : "svg";
}

Status drawChart(const Chart& chart, const std::filesystem::path& file, ImageFormat format) {
  {
    plstream pls;
    pls.sdev(format == ImageFormat::Png ? "pngcairo" : "svgcairo");
    pls.sfnam(file.c_str());
    pls.spage(0.0, 0.0, chart.widthPx, chart.heightPx, 0, 0);
    // PLplot's defaults are red on black: white paper and the report's palette instead.
    pls.scmap0n(16);
    pls.scolbg(255, 255, 255);
    for (int i = 0; i < 8; ++i) pls.scol0(1 + i, kPalette[i].r, kPalette[i].g, kPalette[i].b);
    pls.scol0(kGridGrey, 225, 225, 225);
    pls.scol0(kWhite, 255, 255, 255);
    pls.init();
    pls.adv(0);
    pls.schr(0.0, kTextScale);
    bool anyLegend = false;
    for (const auto& p : chart.panels) anyLegend = anyLegend || hasLegend(p);
    const int columns = std::max(1, chart.columns);
    const int rows = std::max<int>(1, (static_cast<int>(chart.panels.size()) + columns - 1) / columns);
    for (std::size_t i = 0; i < chart.panels.size(); ++i) {
      const int row = static_cast<int>(i) / columns;
      const int column = static_cast<int>(i) % columns;
      const double x0 = static_cast<double>(column) / columns;
      const double x1 = static_cast<double>(column + 1) / columns;
      const double y1 = 1.0 - static_cast<double>(row) / rows;
      const double y0 = 1.0 - static_cast<double>(row + 1) / rows;
      drawPanel(pls, chart.panels[i], anyLegend, x0, x1, y0, y1, chart.widthPx, chart.heightPx);
    }
  }  // the stream's destructor finishes and closes the file
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec) || std::filesystem::file_size(file, ec) == 0) {
    return fail(Errc::Io, fmt::format("PLplot did not write {}", file.string()));
  }
  return {};
}

}  // namespace sb::app::report
