#include "commands.h"

namespace sb::app {

void registerCommands(CLI::App& app, CommandRegistry& registry) {
  registerModelCommands(app, registry);
  registerRunCommands(app, registry);
  registerSessionCommands(app, registry);
  registerBenchCommands(app, registry);
  registerSimCommands(app, registry);
  registerArchiveCommands(app, registry);
  registerReportCommands(app, registry);
  registerServeCommands(app, registry);
  registerReplayCommand(app, registry);
}

}  // namespace sb::app
