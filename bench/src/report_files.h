#pragma once
// Writing a report into its --out directory: the directory checked (never through a symbolic
// link; one that is not empty only with `force`), every figure drawn as PNG and SVG in a private
// temporary directory (PLplot opens its files itself and would follow a link) and copied in
// through db::WriteFile, then index.html.

#include <filesystem>
#include <string>
#include <vector>

#include "analysis/result.h"
#include "report_chart.h"
#include "report_data.h"
#include "report_plot.h"

namespace sb::app::report {

// A directory only this process writes to (mkdtemp: mode 0700, a new name), removed with the object.
class PrivateDirectory {
 public:
  static Result<PrivateDirectory> make();
  PrivateDirectory(PrivateDirectory&& other) noexcept;
  PrivateDirectory& operator=(PrivateDirectory&&) = delete;
  PrivateDirectory(const PrivateDirectory&) = delete;
  PrivateDirectory& operator=(const PrivateDirectory&) = delete;
  ~PrivateDirectory();
  const std::filesystem::path& path() const { return path_; }

 private:
  explicit PrivateDirectory(std::filesystem::path path) : path_(std::move(path)) {}
  std::filesystem::path path_;
};

// A figure's bytes: drawn into `scratch` (PLplot writes a file of its own), read back, removed.
Result<std::string> renderChart(const Chart& chart, ImageFormat format, const PrivateDirectory& scratch);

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
