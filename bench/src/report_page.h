#pragma once
// The report's page: one self-contained index.html (inline CSS, no script, no network, images by
// relative path) built from the report's data and its figures. Pure: the text and the list of
// image files it refers to, nothing written; `report` writes them, the web server may serve them.

#include <string>
#include <string_view>
#include <vector>

#include "report_chart.h"
#include "report_data.h"

namespace sb::app::report {

struct ReportPage {
  std::string html;
  // The image files the page refers to, relative to it: per chart "<stem>.png" (shown) and
  // "<stem>.svg" (linked), in the order of `charts`.
  std::vector<std::string> imageFiles;
};

ReportPage buildReportPage(const ReportData& data, const std::vector<Chart>& charts);

// The parts of that page, for the web server's session page (bench/src/serve_report.h): what is
// between <body> and </body>, with the images at `imageBase` + "<stem>.png" ("" beside the page,
// or a URL path ending in '/'); the style sheet of that content alone (no rule for body); and the
// whole page's style sheet (inline in index.html).
std::string reportBodyHtml(const ReportData& data, const std::vector<Chart>& charts,
                           std::string_view imageBase);
std::string_view reportContentStyle();
std::string reportStyleSheet();

}  // namespace sb::app::report
