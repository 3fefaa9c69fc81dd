#pragma once
// Writing a report into its --out directory: the directory checked (never through a symbolic
// link; one that is not empty only with `force`), every figure drawn as PNG and SVG in a private
// temporary directory (PLplot opens its files itself and would follow a link) and copied in
// through db::WriteFile, then index.html.

#include <filesystem>
#include <vector>

#include "analysis/result.h"
#include "report_data.h"

namespace sb::app::report {

struct ReportFilesOptions {
  bool force = false;  // write into a directory that is not empty, replacing the report's files
};

// Errors: Errc::InvalidArgument for an --out that is a symbolic link, not a directory, or not
// empty without `force` (each named); Errc::Permission for a file in it that is a link (from
// WriteFile); Errc::Io for what the system refuses. Returns the files written, index.html last.
Result<std::vector<std::filesystem::path>> writeReport(const ReportData& data,
                                                       const std::filesystem::path& out,
                                                       const ReportFilesOptions& options);

}  // namespace sb::app::report
