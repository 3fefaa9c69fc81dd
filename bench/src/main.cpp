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
#include "progress_render.h"
#include "signals.h"

namespace {

// The commands that read the stop flags; every other one keeps the signals' default action.
bool handlesStop(const CLI::App& app) {
  static const std::set<std::string> kHandling = {"run", "resume", "replay", "monitor", "sim", "serve"};
  for (const CLI::App* command : app.get_subcommands()) {
    if (kHandling.count(command->get_name()) != 0) return true;
  }
  return false;
}

// The sub-command parsed (deepest), as the messages name it: "run", "model scurve"; "" for none.
std::string commandPath(CLI::App& app) {
  std::string path;
  CLI::App* at = &app;
  while (true) {
    const auto parsed = at->get_subcommands();
    if (parsed.empty()) return path;
    at = parsed.front();
    path += (path.empty() ? "" : " ") + at->get_name();
  }
}

CLI::App* parsedCommand(CLI::App& app) {
  CLI::App* at = &app;
  while (!at->get_subcommands().empty()) at = at->get_subcommands().front();
  return at;
}

// `starbench --db FILE <command>`: the same as `--db FILE` after the command, for the commands
// that use a store. Empty when applied; else the message.
std::string applyDbBeforeCommand(CLI::App& app, const std::string& db) {
  CLI::App* command = parsedCommand(app);
  CLI::Option* own = command == &app ? nullptr : command->get_option_no_throw("--db");
  if (own == nullptr) return "--db: this command uses no session store";
  if (own->count() > 0) {
    if (own->as<std::string>() != db) return "--db given twice, before and after the command";
    return {};
  }
  own->add_result(db);
  own->run_callback();
  return {};
}

}  // namespace

int main(int argc, char** argv) {
  // First of all: a SIGINT / SIGTERM at any later moment of a run is a stop request, so the run
  // still stores its session as interrupted and prints `session N`.
  sb::app::installStopHandlers();
  CLI::App app{"starbench: star-sensor calibration bench (turntable, star simulator, sensor link)"};
  app.set_version_flag("--version", STARBENCH_VERSION);
  app.require_subcommand(1);
  // Options the program takes before or after any command: a command passes what it does not
  // know up to here (CLI11's fallthrough, inherited by the commands registered after it).
  app.fallthrough();
  bool verbose = false;
  app.add_flag("-v,--verbose", verbose, "the drivers' messages on stderr too (always in the session log)");
  std::string dbBeforeCommand;
  auto* db = app.add_option("--db", dbBeforeCommand, "the session store, for the commands that use one");
  sb::app::CommandRegistry registry;
  sb::app::registerCommands(app, registry);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    // --help and --version print as CLI11 does; an error is the one line the docs promise.
    if (e.get_exit_code() == 0) return app.exit(e);
    const std::string command = commandPath(app);
    fmt::print(stderr, "starbench{}{}: {} (see starbench {}--help)\n", command.empty() ? "" : " ", command,
               e.what(), command.empty() ? "" : command + " ");
    return sb::app::kExitUsage;
  }
  if (db->count() > 0) {
    if (const std::string problem = applyDbBeforeCommand(app, dbBeforeCommand); !problem.empty()) {
      fmt::print(stderr, "starbench {}: {}\n", commandPath(app), problem);
      return sb::app::kExitUsage;
    }
  }
  sb::app::setUpProgramLog(verbose);
  if (!handlesStop(app)) sb::app::restoreDefaultStopAction();
  try {
    return registry.run();
  } catch (const std::exception& e) {
    fmt::print(stderr, "starbench: {}\n", e.what());
    return sb::app::kExitFailed;
  }
}
