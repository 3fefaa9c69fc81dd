#include "commands.h"

namespace sb::app {

void registerCommands(CLI::App& app, CommandRegistry& registry) {
  registerModelCommands(app, registry);
}

}  // namespace sb::app
