#pragma once
// A report figure as plain data: panels of series with titles, axis labels (with units) and a
// caption. Built from a session's data by report_figures.h (pure), drawn by report_plot.h
// (PLplot, PNG and SVG), so what a figure shows can be tested without drawing it and another
// front end (the web server) can draw the same figures.

#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sb::app::report {

// Colours of the report's palette (report_plot.cpp maps them), readable on white and in grey.
enum class Colour { Black, Blue, Orange, Green, Red, Purple, Brown, Grey };

struct Series {
  enum class Style {
    Points,     // markers at (x, y)
    Line,       // a polyline through (x, y) in the given order
    Dashed,     // likewise, dashed
    Bars,       // vertical bars from 0 to y, centred on x, `barWidth` wide
    Arrows,     // from (x, y) by (dx, dy) in the panel's units, scaled by `arrowScale`
    OpenPoints  // hollow markers (the paper's figures beside the session's)
  };
  std::string label;  // legend text; "" keeps the series out of the legend
  Style style = Style::Points;
  Colour colour = Colour::Blue;
  std::vector<double> x;
  std::vector<double> y;
  std::vector<double> yError;  // empty, or one standard error per point (drawn as +-)
  std::vector<double> dx;      // Arrows only
  std::vector<double> dy;
  double barWidth = 0.8;
  double arrowScale = 1.0;
};

struct Panel {
  std::string title;
  std::string xLabel;  // with the unit, e.g. "true position x (px)"
  std::string yLabel;
  std::vector<Series> series;
  // Axis ranges; absent: from the data with a margin.
  std::optional<double> xMin, xMax, yMin, yMax;
  bool yFromZero = false;    // bars and standard deviations: the axis starts at 0
  bool equalAspect = false;  // vector maps: one unit is as long on both axes
  std::string note;          // one line under the plot (e.g. an arrow's scale)
  // Named ticks along x instead of numbers (bars per scan); empty: numbered ticks.
  std::vector<std::pair<double, std::string>> xTicks;
};

struct Chart {
  std::string stem;     // file name without extension: "scurve-center-x" -> .png and .svg
  std::string title;    // the figure's heading on the page
  std::string caption;  // what the figure shows, under it on the page
  int widthPx = 1200;
  int heightPx = 800;
  int columns = 1;  // panels laid out in this many columns, row by row
  std::vector<Panel> panels;
};

}  // namespace sb::app::report
