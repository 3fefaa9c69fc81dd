// `starbench sim`: the simulated bench served to other programs (or another starbench) on TCP
// ports of 127.0.0.1 and a pseudo-terminal each, on the steady clock, until SIGINT / SIGTERM.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "devices/pty_endpoint.h"
#include "devices/sim/instrument_server.h"
#include "devices/tcp_listener.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

struct SimArgs {
  CommonArgs common;
  bool json = false;
  std::string host = "127.0.0.1";
  int turntablePort = 5025;
  int starSimulatorPort = 5026;
  int sensorPort = 6100;
  std::string ptyDir;  // empty: defaultPtyLinkPath(<instrument>)
  bool noPty = false;
  bool noTcp = false;
};

int serveSim(const SimArgs& args) {
  constexpr std::string_view kCommand = "sim";
  auto source = loadBenchSource(args.common.benchPath);
  if (!source) return reportError(kCommand, source.error());
  auto simulated = makeSimulatedBench(source->config, /*simulatedTime=*/false);
  if (!simulated) return reportError(kCommand, simulated.error());
  auto& bench = *simulated->bench;

  std::vector<std::unique_ptr<devices::sim::InstrumentServer>> servers;
  std::vector<devices::sim::ServedInstrument> served;
  for (const auto& named : bench.instruments()) {
    std::vector<std::unique_ptr<devices::DeviceEndpoint>> endpoints;
    devices::sim::ServedInstrument where;
    where.instrument = named.name;
    if (!args.noTcp) {
      devices::TcpListenerSettings tcp;
      tcp.bindAddress = args.host;
      const int port = named.name == "turntable" ? args.turntablePort
                       : named.name == "sensor"  ? args.sensorPort
                                                 : args.starSimulatorPort;
      tcp.port = static_cast<std::uint16_t>(port);
      auto listener = devices::TcpListener::create(tcp);
      if (!listener) {
        return reportError(kCommand, Error{Errc::Io, fmt::format("{}: cannot listen on {}:{}: {}", named.name, args.host,
                                                                 port, listener.error().message)});
      }
      where.tcp = (*listener)->address();
      endpoints.push_back(std::move(*listener));
    }
    if (!args.noPty) {
      devices::PtySettings pty;
      pty.linkPath = args.ptyDir.empty() ? devices::defaultPtyLinkPath(named.name)
                                         : std::filesystem::path(args.ptyDir) / named.name;
      auto endpoint = devices::PtyEndpoint::create(pty);
      if (!endpoint) {
        return reportError(kCommand, Error{Errc::Io, fmt::format("{}: cannot create a pty at {}: {}", named.name,
                                                                 pty.linkPath.string(), endpoint.error().message)});
      }
      where.pty = (*endpoint)->address();
      endpoints.push_back(std::move(*endpoint));
    }
    if (endpoints.empty()) {
      fmt::print(stderr, "starbench sim: --no-tcp and --no-pty leave nothing to serve on\n");
      return kExitUsage;
    }
    devices::sim::InstrumentServerOptions options;
    options.name = named.name;
    options.instrumentMutex = &bench.mutex();
    servers.push_back(std::make_unique<devices::sim::InstrumentServer>(*named.instrument, std::move(endpoints),
                                                                       *simulated->clock, options));
    served.push_back(where);
  }
  const auto& stop = installStopHandlers();
  for (auto& s : servers) s->start();
  for (const auto& s : served) {
    if (args.json) {
      nlohmann::json j{{"instrument", s.instrument}};
      j["tcp"] = s.tcp.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.tcp);
      j["pty"] = s.pty.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.pty);
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print("{:<15} tcp {:<21} pty {}\n", s.instrument, s.tcp.empty() ? "-" : s.tcp, s.pty.empty() ? "-" : s.pty);
    }
  }
  if (!args.json) fmt::print("serving bench '{}'; Ctrl-C stops\n", source->config.name);
  std::fflush(stdout);
  while (!stop.load()) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  for (auto& s : servers) s->stop();
  if (!args.json) fmt::print("stopped\n");
  return kExitOk;
}

}  // namespace

void registerSimCommands(CLI::App& app, CommandRegistry& registry) {
  auto args = std::make_shared<SimArgs>();
  auto* sim = app.add_subcommand("sim", "serve the simulated instruments on TCP ports and pseudo-terminals");
  addDbOption(*sim, args->common);
  addBenchOption(*sim, args->common);
  sim->add_flag("--json", args->json, "one JSON object per instrument and line once all are listening");
  sim->add_option("--host", args->host, "address to listen on")->capture_default_str();
  sim->add_option("--turntable-port", args->turntablePort, "TCP port (0: any free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  sim->add_option("--star-simulator-port", args->starSimulatorPort, "TCP port (0: any free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  sim->add_option("--sensor-port", args->sensorPort, "TCP port (0: any free one)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  sim->add_option("--pty-dir", args->ptyDir, "directory of the pty symlinks <dir>/<instrument>");
  sim->add_flag("--no-pty", args->noPty, "serve on TCP only");
  sim->add_flag("--no-tcp", args->noTcp, "serve on ptys only");
  sim->callback([&registry, args] { registry.select([args] { return serveSim(*args); }); });
}

}  // namespace sb::app
