// `starbench sim`: the simulated bench served to other programs (or another starbench) on TCP
// ports of 127.0.0.1 and a pseudo-terminal each, on the steady clock, until SIGINT / SIGTERM.

#include <fcntl.h>
#include <fmt/core.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "commands.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument_server.h"
#include "devices/sim/pty_endpoint.h"
#include "signals.h"
#include "wiring.h"

namespace sb::app {
namespace {

struct SimArgs {
  CommonArgs common;
  bool json = false;
  std::string host = "127.0.0.1";
  // -1: not given (the bench file's `port` of a served instrument, else the ICD's port).
  int turntablePort = -1;
  int starSimulatorPort = -1;
  int sensorPort = -1;
  std::string ptyDir;  // empty: stablePtyDirectory()
  bool noPty = false;
  bool noTcp = false;
};

// Blocks SIGINT / SIGTERM in this thread (and so in the serving threads started after it), so
// that the handler runs here, where sigsuspend() waits for it: no polling while serving.
class StopSignalsHere {
 public:
  StopSignalsHere() {
    sigset_t stops;
    sigemptyset(&stops);
    sigaddset(&stops, SIGINT);
    sigaddset(&stops, SIGTERM);
    pthread_sigmask(SIG_BLOCK, &stops, &previous_);
  }
  ~StopSignalsHere() { pthread_sigmask(SIG_SETMASK, &previous_, nullptr); }
  StopSignalsHere(const StopSignalsHere&) = delete;
  StopSignalsHere& operator=(const StopSignalsHere&) = delete;
  void waitFor(const std::atomic<bool>& stop) {
    sigset_t waiting = previous_;
    sigdelset(&waiting, SIGINT);
    sigdelset(&waiting, SIGTERM);
    while (!stop.load()) sigsuspend(&waiting);
  }

 private:
  sigset_t previous_{};
};

// The default place of `sim`'s pty links: <tmp>/starbench-sim-<uid>/<instrument>, the same at
// every start, so that a bench file (`path = "/tmp/starbench-sim-0/turntable"`) or a terminal
// program can name it. It is not a run directory (<tmp>/starbench-<pid>, which the next server
// removes once its process is gone): it has no PID in its name and stays. Like the run
// directories it is created private (0700), and one that is a symbolic link, another user's or
// open to others is refused, since the links are created and renamed inside it. One `sim` at a
// time serves there: it holds an flock on <dir>/lock (released by the kernel if it dies, so a
// killed server leaves nothing that blocks the next); a second one is told to use --pty-dir.
class StablePtyDirectory {
 public:
  static Result<StablePtyDirectory> claim() {
    std::error_code ec;
    const std::filesystem::path tmp = std::filesystem::temp_directory_path(ec);
    if (ec) return fail(Errc::Io, "no temporary directory for the pty links: " + ec.message());
    StablePtyDirectory d;
    d.path_ = tmp / fmt::format("starbench-sim-{}", ::geteuid());
    const std::string where = d.path_.string();
    if (::mkdir(where.c_str(), 0700) != 0 && errno != EEXIST)
      return fail(Errc::Io, fmt::format("cannot create {}: {}", where, std::strerror(errno)));
    struct stat info {};
    if (::lstat(where.c_str(), &info) != 0 || !S_ISDIR(info.st_mode) || info.st_uid != ::geteuid() ||
        (info.st_mode & 077) != 0) {
      return fail(Errc::Permission,
                  where +
                      " is not a private directory of this user's (a symbolic link, planted, or open to "
                      "others): refused; remove it or give --pty-dir");
    }
    const std::string lock = (d.path_ / "lock").string();
    d.lockFd_ = ::open(lock.c_str(), O_RDWR | O_CREAT | O_NOFOLLOW | O_CLOEXEC, 0600);
    if (d.lockFd_ < 0) return fail(Errc::Io, fmt::format("cannot open {}: {}", lock, std::strerror(errno)));
    if (::flock(d.lockFd_, LOCK_EX | LOCK_NB) != 0) {
      return fail(Errc::Io, "another `starbench sim` of this user serves its ptys at " + where +
                                ": stop it, or give this one --pty-dir");
    }
    return d;
  }
  StablePtyDirectory(StablePtyDirectory&& other) noexcept
      : path_(std::move(other.path_)), lockFd_(std::exchange(other.lockFd_, -1)) {}
  StablePtyDirectory& operator=(StablePtyDirectory&&) = delete;
  StablePtyDirectory(const StablePtyDirectory&) = delete;
  StablePtyDirectory& operator=(const StablePtyDirectory&) = delete;
  ~StablePtyDirectory() {
    if (lockFd_ >= 0) ::close(lockFd_);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  StablePtyDirectory() = default;
  std::filesystem::path path_;
  int lockFd_ = -1;
};

// The bench file's `port` / `pty_link` of a served simulated instrument; the command line's
// ports and --pty-dir where the file says nothing.
devices::sim::InstrumentEndpoints endpointsFor(const std::string& name, const acq::LinkConfig& link,
                                               int cliPort, const SimArgs& args) {
  devices::sim::InstrumentEndpoints e;
  e.instrument = name;
  const bool served = link.kind == acq::LinkKind::Sim;
  const int icdPort = name == "turntable" ? devices::turntable_icd::kTcpPort
                      : name == "sensor"  ? devices::kSensorTcpPort
                                          : devices::star_simulator_icd::kTcpPort;
  int port = icdPort;
  if (served && link.simTransport == acq::SimTransport::Tcp) port = link.tcp.port;
  if (cliPort >= 0) port = cliPort;
  e.port = static_cast<std::uint16_t>(port);
  if (served && link.simTransport == acq::SimTransport::Pty && !link.ptyLink.empty())
    e.ptyLink = link.ptyLink;
  if (!args.ptyDir.empty()) e.ptyLink = std::filesystem::path(args.ptyDir) / name;
  return e;
}

int serveSim(const SimArgs& args) {
  constexpr std::string_view kCommand = "sim";
  if (args.noPty && args.noTcp) {
    fmt::print(stderr, "starbench sim: --no-tcp and --no-pty leave nothing to serve on\n");
    return kExitUsage;
  }
  auto source = loadBenchSource(args.common.benchPath);
  if (!source) return reportError(kCommand, source.error());
  const acq::BenchConfig& config = source->config;
  auto simulated = makeSimulatedBench(config, /*simulatedTime=*/false);
  if (!simulated) return reportError(kCommand, simulated.error());
  auto& bench = *simulated->bench;
  auto wrappers = makeLinkFaultWrappers(config, bench, simulated->start);
  if (!wrappers) return reportError(kCommand, wrappers.error());

  // Outlives the server (declared first): the lock is held while the links exist.
  std::optional<StablePtyDirectory> stableDirectory;
  if (!args.noPty && args.ptyDir.empty()) {
    auto claimed = StablePtyDirectory::claim();
    if (!claimed) return reportError(kCommand, claimed.error());
    stableDirectory.emplace(std::move(*claimed));
    devices::removeStalePtyDirectories();  // what killed runs left; `sim` itself leaves none
  }

  devices::sim::BenchServeOptions options;
  options.tcp = !args.noTcp;
  if (stableDirectory) options.ptyDirectory = stableDirectory->path();
  options.pty = !args.noPty;
  options.bindAddress = args.host;
  options.endpoints = {
      endpointsFor("turntable", config.turntable.link, args.turntablePort, args),
      endpointsFor("star_simulator", config.starSimulator.link, args.starSimulatorPort, args),
      endpointsFor("sensor", config.sensor.link, args.sensorPort, args)};
  options.wrapped = wrappers->named();
  // Who connects, leaves or takes an instrument over from whom, as it happens (serving threads).
  auto printing = std::make_shared<std::mutex>();
  const bool json = args.json;
  options.onEvent = [printing, json](const devices::sim::ServerEvent& event) {
    std::lock_guard lock(*printing);
    if (json) {
      nlohmann::json j{{"event", devices::sim::toString(event.kind)},
                       {"instrument", event.instrument},
                       {"endpoint", event.endpoint},
                       {"host", event.host}};
      if (event.kind == devices::sim::ServerEvent::Kind::TakenOver) j["previous_host"] = event.other;
      if (event.kind == devices::sim::ServerEvent::Kind::HostLeft) j["why"] = event.other;
      fmt::print("{}\n", j.dump());
    } else {
      fmt::print("{}\n", devices::sim::describe(event));
    }
    std::fflush(stdout);
  };

  StopSignalsHere signalsHere;
  const auto& stop = installStopHandlers();
  auto server = devices::sim::BenchServer::start(bench, options);
  if (!server) return reportError(kCommand, Error{Errc::Io, server.error().message});
  {
    std::lock_guard lock(*printing);
    for (const auto& s : (*server)->listening()) {
      if (args.json) {
        nlohmann::json j{{"instrument", s.instrument}};
        j["tcp"] = s.tcp.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.tcp);
        j["pty"] = s.pty.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.pty);
        fmt::print("{}\n", j.dump());
      } else {
        fmt::print("{:<15} tcp {:<21} pty {}\n", s.instrument, s.tcp.empty() ? "-" : s.tcp,
                   s.pty.empty() ? "-" : s.pty);
      }
    }
    if (!args.json) fmt::print("serving bench '{}'; Ctrl-C stops\n", config.name);
    std::fflush(stdout);
  }
  signalsHere.waitFor(stop);
  (*server)->stop();
  server->reset();  // the endpoints go: the pty symlinks and this process's run directory with them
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
  sim->add_option("--turntable-port", args->turntablePort,
                  "TCP port (0: any free one; default: the bench file's, else the ICD's)")
      ->check(CLI::Range(0, 65535));
  sim->add_option("--star-simulator-port", args->starSimulatorPort,
                  "TCP port (0: any free one; default: the bench file's, else the ICD's)")
      ->check(CLI::Range(0, 65535));
  sim->add_option("--sensor-port", args->sensorPort,
                  "TCP port (0: any free one; default: the bench file's, else the ICD's)")
      ->check(CLI::Range(0, 65535));
  sim->add_option("--pty-dir", args->ptyDir,
                  "directory of the pty symlinks <dir>/<instrument> (default: <tmp>/starbench-sim-<uid>, the "
                  "same at every start)");
  sim->add_flag("--no-pty", args->noPty, "serve on TCP only");
  sim->add_flag("--no-tcp", args->noTcp, "serve on ptys only");
  sim->callback([&registry, args] { registry.select([args] { return serveSim(*args); }); });
}

}  // namespace sb::app
