#include "commands.h"

namespace sb::app {

void registerModelCommands(CLI::App& app, CommandRegistry& registry) {
  auto* model = app.add_subcommand("model", "the paper's analytic S-curve model against pixel integration");
  model->require_subcommand(1);
  auto* scurve = model->add_subcommand("scurve", "analytic A, phi, B and the pixel-integrated S-curve");
  scurve->callback([&registry] { registry.select([] { return kExitFailed; }); });
}

}  // namespace sb::app
