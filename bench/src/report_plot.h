#pragma once
// Drawing a report figure (report_chart.h) with PLplot's C++ API: PNG through the pngcairo
// device, SVG through svgcairo, on a white background with the report's palette.
//
// PLplot opens the file itself (fopen: it would follow a symbolic link), so callers draw into a
// directory of their own (report_files.h makes a private one) and copy the bytes out safely.
// Not thread-safe: PLplot keeps its streams in process-wide state.

#include <filesystem>

#include "analysis/result.h"
#include "report_chart.h"

namespace sb::app::report {

enum class ImageFormat { Png, Svg };

const char* extension(ImageFormat format);  // "png" | "svg"

// Draws `chart` at chart.widthPx x chart.heightPx into `file` (created or replaced).
// Errors: Errc::Io when the file was not written.
Status drawChart(const Chart& chart, const std::filesystem::path& file, ImageFormat format);

}  // namespace sb::app::report
