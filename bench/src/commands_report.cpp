// `starbench report SESSION --out DIR [--force]`: the session's test report (index.html with
// PNG and SVG figures), from the store file or the archive alone, which is only read (docs/report.md).

#include <fmt/core.h>

#include <memory>
#include <string>

#include "commands.h"
#include "db/store.h"
#include "report_data.h"
#include "report_files.h"
#include "session_source.h"
#include "wiring.h"

namespace sb::app {
namespace {

struct ReportArgs {
  CommonArgs common;
  db::SessionId session = 0;
  std::string outDir;
  bool force = false;
};

int writeSessionReport(const ReportArgs& args) {
  // The file or the archive; a missing or foreign one is the user's to fix (a configuration error).
  auto store = openSessionReader(args.common.dbPath);
  if (!store) return reportError("report", store.error());
  if (auto found = (*store)->checkSession(args.session); !found)
    return reportError("report", Error{Errc::Config, found.error().message});
  auto data = report::loadReportData(**store, args.session);
  if (!data) return reportError("report", data.error());
  for (const auto& note : data->analysisNotes) fmt::print(stderr, "starbench report: note: {}\n", note);
  auto files = report::writeReport(*data, args.outDir, report::ReportFilesOptions{args.force});
  if (!files) return reportError("report", files.error());
  if (data->analysedForReport) {
    fmt::print(stderr,
               "starbench report: session {} has no stored analysis run: analysed for the report with the "
               "default options, not stored\n",
               args.session);
  }
  for (const auto& f : *files) fmt::print("{}\n", f.string());
  return kExitOk;
}

}  // namespace

void registerReportCommands(CLI::App& app, CommandRegistry& registry) {
  auto args = std::make_shared<ReportArgs>();
  auto* report =
      app.add_subcommand("report", "write a session's test report: index.html with PNG and SVG plots");
  report->add_option("SESSION", args->session, "session number")->required();
  report->add_option("--out", args->outDir, "directory for the report (created if needed; must be empty)")
      ->required();
  report->add_flag(
      "--force", args->force,
      "write into a directory that is not empty, replacing the report's files (never through a link)");
  addDbOption(*report, args->common);
  report->callback([&registry, args] { registry.select([args] { return writeSessionReport(*args); }); });
}

}  // namespace sb::app
