// starbench: the star-sensor calibration bench program.
// Every sub-command lives in its own commands_*.cpp; this file installs the stop handling, builds
// the command line and turns setup exceptions into one clear message and a non-zero exit.

#include <fmt/core.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <exception>
#include <set>
#include <string>

#include "commands.h"
#include "signals.h"

namespace {

// The commands that read the stop flags; every other one keeps the signals' default action.
bool handlesStop(const CLI::App& app) {
  static const std::set<std::string> kHandling = {"run", "resume", "replay", "monitor", "sim"};
  for (const CLI::App* command : app.get_subcommands()) {
    if (kHandling.count(command->get_name()) != 0) return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  // First of all: a SIGINT / SIGTERM at any later moment of a run is a stop request, so the run
  // still stores its session as interrupted and prints `session N`.
  sb::app::installStopHandlers();
  CLI::App app{"starbench: star-sensor calibration bench (turntable, star simulator, sensor link)"};
  app.set_version_flag("--version", STARBENCH_VERSION);
  app.require_subcommand(1);
  sb::app::CommandRegistry registry;
  sb::app::registerCommands(app, registry);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : sb::app::kExitUsage;
  }
  if (!handlesStop(app)) sb::app::restoreDefaultStopAction();
  try {
    return registry.run();
  } catch (const std::exception& e) {
    fmt::print(stderr, "starbench: {}\n", e.what());
    return sb::app::kExitFailed;
  }
}
