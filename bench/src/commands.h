#pragma once
// How sub-commands plug into the program: each commands_*.cpp adds its sub-command(s) to the
// CLI11 app and sets the action the registry runs after parsing.

#include <CLI/CLI.hpp>
#include <functional>

namespace sb::app {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;  // run failed or aborted
inline constexpr int kExitUsage = 2;   // bad usage or configuration

class CommandRegistry {
 public:
  // The action of the sub-command that was parsed; set from its callback.
  void select(std::function<int()> action) { action_ = std::move(action); }
  int run() const { return action_ ? action_() : kExitUsage; }

 private:
  std::function<int()> action_;
};

void registerCommands(CLI::App& app, CommandRegistry& registry);

// One registration function per commands_*.cpp.
void registerModelCommands(CLI::App& app, CommandRegistry& registry);
void registerModelExport(CLI::App& model, CommandRegistry& registry);    // model export
void registerRunCommands(CLI::App& app, CommandRegistry& registry);      // run, resume, analyse
void registerSessionCommands(CLI::App& app, CommandRegistry& registry);  // sessions, show, events, export
void registerBenchCommands(CLI::App& app, CommandRegistry& registry);    // ports, check, move, monitor
void registerSimCommands(CLI::App& app, CommandRegistry& registry);      // sim
void registerArchiveCommands(CLI::App& app, CommandRegistry& registry);  // archive init/push, history
void registerReportCommands(CLI::App& app, CommandRegistry& registry);   // report
void registerServeCommands(CLI::App& app, CommandRegistry& registry);    // serve
void registerReplayCommand(CLI::App& app, CommandRegistry& registry);    // replay

}  // namespace sb::app
