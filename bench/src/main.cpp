// starbench: the star-sensor calibration bench program.
// Every sub-command lives in its own commands_*.cpp; this file only builds the command line and
// turns setup exceptions into one clear message and a non-zero exit.

#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>
#include <fmt/core.h>

#include "commands.h"

int main(int argc, char** argv) {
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
  try {
    return registry.run();
  } catch (const std::exception& e) {
    fmt::print(stderr, "starbench: {}\n", e.what());
    return sb::app::kExitFailed;
  }
}
