#include "report_files.h"

#include <fmt/core.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

#include "db/safe_file.h"
#include "report_figures.h"
#include "report_page.h"

namespace sb::app::report {
namespace {

namespace fs = std::filesystem;

Status checkOutputDirectory(const fs::path& out, bool force) {
  std::error_code ec;
  const auto status = fs::symlink_status(out, ec);
  if (status.type() == fs::file_type::symlink) {
    return fail(
        Errc::InvalidArgument,
        fmt::format("--out {} is a symbolic link: not followed; give the directory itself", out.string()));
  }
  if (status.type() == fs::file_type::not_found) {
    if (!fs::create_directories(out, ec) && ec)
      return fail(Errc::Io,
                  fmt::format("--out {}: cannot create the directory: {}", out.string(), ec.message()));
    return {};
  }
  if (ec) return fail(Errc::Io, fmt::format("--out {}: {}", out.string(), ec.message()));
  if (status.type() != fs::file_type::directory)
    return fail(Errc::InvalidArgument, fmt::format("--out {} exists and is not a directory", out.string()));
  const bool empty = fs::is_empty(out, ec);
  if (ec)
    return fail(Errc::Io, fmt::format("--out {}: cannot list the directory: {}", out.string(), ec.message()));
  if (!empty && !force) {
    return fail(
        Errc::InvalidArgument,
        fmt::format("--out {} is not empty: choose an empty or new directory, or use --force to replace "
                    "the report's files in it",
                    out.string()));
  }
  return {};
}

Result<std::string> readBytes(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream bytes;
  bytes << in.rdbuf();
  if (!in) return fail(Errc::Io, fmt::format("cannot read back {}", file.string()));
  return bytes.str();
}

Status writeFile(const fs::path& file, std::string_view bytes, bool force) {
  auto out = db::WriteFile::open(file, force ? db::WriteMode::Replace : db::WriteMode::CreateNew);
  if (!out) return tl::unexpected(out.error());
  if (auto ok = out->write(bytes); !ok) return ok;
  return out->close();
}

}  // namespace

Result<PrivateDirectory> PrivateDirectory::make() {
  std::error_code ec;
  fs::path base = fs::temp_directory_path(ec);
  if (ec) base = "/tmp";
  std::string name = (base / "starbench-report-XXXXXX").string();
  if (::mkdtemp(name.data()) == nullptr)
    return fail(Errc::Io, fmt::format("cannot make a temporary directory in {}: {}", base.string(),
                                      std::strerror(errno)));
  return PrivateDirectory(fs::path(name));
}

PrivateDirectory::PrivateDirectory(PrivateDirectory&& other) noexcept : path_(std::move(other.path_)) {
  other.path_.clear();
}

PrivateDirectory::~PrivateDirectory() {
  std::error_code ec;
  if (!path_.empty()) fs::remove_all(path_, ec);
}

Result<std::string> renderChart(const Chart& chart, ImageFormat format, const PrivateDirectory& scratch) {
  const fs::path drawn = scratch.path() / (chart.stem + "." + extension(format));
  if (auto ok = drawChart(chart, drawn, format); !ok) return tl::unexpected(ok.error());
  auto bytes = readBytes(drawn);
  std::error_code ec;
  fs::remove(drawn, ec);
  return bytes;
}

Result<std::vector<fs::path>> writeReport(const ReportData& data, const fs::path& out,
                                          const ReportFilesOptions& options) {
  if (auto ok = checkOutputDirectory(out, options.force); !ok) return tl::unexpected(ok.error());
  const auto charts = reportCharts(data);
  const auto page = buildReportPage(data, charts);
  auto scratch = PrivateDirectory::make();
  if (!scratch) return tl::unexpected(scratch.error());
  std::vector<fs::path> written;
  for (const auto& chart : charts) {
    for (auto format : {ImageFormat::Png, ImageFormat::Svg}) {
      const std::string name = chart.stem + "." + extension(format);
      auto bytes = renderChart(chart, format, *scratch);
      if (!bytes) return tl::unexpected(bytes.error());
      if (auto ok = writeFile(out / name, *bytes, options.force); !ok) return tl::unexpected(ok.error());
      written.push_back(out / name);
    }
  }
  if (auto ok = writeFile(out / "index.html", page.html, options.force); !ok)
    return tl::unexpected(ok.error());
  written.push_back(out / "index.html");
  return written;
}

}  // namespace sb::app::report
