// Serving simulated instruments on ptys and TCP ports.

#include "devices/sim/instrument_server.h"

#include <algorithm>
#include <array>
#include <cstdio>
#include <utility>

#include "devices/pty_endpoint.h"
#include "devices/sim/sim_bench.h"
#include "devices/tcp_listener.h"

namespace sb::devices::sim {

InstrumentServer::InstrumentServer(SimulatedInstrument& instrument,
                                   std::vector<std::unique_ptr<DeviceEndpoint>> endpoints, Clock& clock,
                                   InstrumentServerOptions options)
    : instrument_(instrument), endpoints_(std::move(endpoints)), clock_(clock), options_(std::move(options)) {}

InstrumentServer::~InstrumentServer() { stop(); }

void InstrumentServer::start() {
  if (thread_.joinable()) return;
  stopRequested_ = false;
  thread_ = std::thread([this] { run(); });
}

void InstrumentServer::stop() {
  stopRequested_ = true;
  if (thread_.joinable()) thread_.join();
}

void InstrumentServer::EndpointsLink::dropLink() {
  for (auto& endpoint : server_.endpoints_) endpoint->dropLink();
}

void InstrumentServer::EndpointsLink::restoreLink() {
  // A restore that fails (no pty left) leaves the link down; the host keeps timing out, which is
  // what a link that does not come back looks like.
  for (auto& endpoint : server_.endpoints_) (void)endpoint->restoreLink();
}

void InstrumentServer::run() {
  std::vector<bool> hostThere(endpoints_.size(), false);
  std::array<std::uint8_t, 4096> buffer{};
  std::vector<std::uint8_t> out;
  auto withInstrument = [this](auto&& call) {
    if (options_.instrumentMutex != nullptr) {
      std::lock_guard lock(*options_.instrumentMutex);
      call();
    } else {
      call();
    }
  };
  while (!stopRequested_) {
    // A host leaving is a link reset for the instrument (its half line and unsent replies are
    // gone). An arrival is not: the new host's first bytes may already have been read and
    // answered by the time its arrival is noticed here.
    for (std::size_t i = 0; i < endpoints_.size(); ++i) {
      const bool there = endpoints_[i]->waitForHost(Nanos{0});
      if (there != hostThere[i]) {
        hostThere[i] = there;
        if (there) {
          ++hostConnects_;
        } else {
          withInstrument([&] { instrument_.linkReset(clock_.now()); });
        }
      }
    }
    // Wait for host bytes no longer than until the instrument's next output is due.
    Nanos wait = std::chrono::duration_cast<Nanos>(options_.pollInterval);
    withInstrument([&] {
      if (auto next = instrument_.nextOutputAt()) wait = std::clamp(*next - clock_.now(), Nanos{0}, wait);
    });
    for (std::size_t i = 0; i < endpoints_.size(); ++i) {
      // Only the first endpoint waits; the others are polled.
      auto got = endpoints_[i]->read(buffer, i == 0 ? wait : Nanos{0});
      while (got) {
        const std::span<const std::uint8_t> bytes(buffer.data(), *got);
        withInstrument([&] { instrument_.receive(bytes, clock_.now()); });
        got = endpoints_[i]->read(buffer, Nanos{0});
      }
    }
    if (endpoints_.empty()) clock_.sleepFor(wait);
    out.clear();
    withInstrument([&] { instrument_.produce(clock_.now(), out); });
    if (out.empty()) continue;
    for (std::size_t i = 0; i < endpoints_.size(); ++i) {
      // No host there: the bytes are lost, as on a wire nobody listens to.
      if (hostThere[i]) (void)endpoints_[i]->writeAll(out, options_.writeTimeout);
    }
  }
}

// ---------------------------------------------------------------------------------------------

BenchServer::~BenchServer() { stop(); }

void BenchServer::stop() {
  for (auto& server : servers_) server->stop();
}

InstrumentServer* BenchServer::server(const std::string& instrument) {
  for (std::size_t i = 0; i < listening_.size(); ++i) {
    if (listening_[i].instrument == instrument) return servers_[i].get();
  }
  return nullptr;
}

Result<std::unique_ptr<BenchServer>> BenchServer::start(SimBench& bench, const BenchServeOptions& options) {
  std::unique_ptr<BenchServer> served(new BenchServer());
  std::uint16_t port = options.basePort;
  for (const NamedInstrument& named : bench.instruments()) {
    std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
    ServedInstrument where{named.name, "", ""};
    if (options.tcp) {
      auto listener = TcpListener::create(TcpListenerSettings{"127.0.0.1", port});
      if (!listener) return tl::unexpected(listener.error());
      where.tcp = (*listener)->address();
      endpoints.push_back(std::move(*listener));
      if (port != 0) ++port;
    }
    if (options.pty) {
      const std::filesystem::path link = options.ptyDirectory.empty() ? defaultPtyLinkPath(named.name)
                                                                      : options.ptyDirectory / named.name;
      const unsigned baud = named.name == "turntable" ? 115200u : named.name == "star_simulator" ? 9600u : 921600u;
      auto pty = PtyEndpoint::create(PtySettings{link, baud});
      if (!pty) return tl::unexpected(pty.error());
      where.pty = (*pty)->address();
      endpoints.push_back(std::move(*pty));
    }
    InstrumentServerOptions serverOptions;
    serverOptions.name = named.name;
    serverOptions.pollInterval = options.pollInterval;
    serverOptions.instrumentMutex = &bench.mutex();
    served->servers_.push_back(
        std::make_unique<InstrumentServer>(*named.instrument, std::move(endpoints), bench.clock(), serverOptions));
    served->listening_.push_back(std::move(where));
  }
  for (auto& server : served->servers_) server->start();
  return served;
}

namespace {
std::string jsonString(const std::string& text) {
  if (text.empty()) return "null";
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') {
      quoted += '\\';
      quoted += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\u%04x", static_cast<unsigned>(c));
      quoted += escaped;
    } else {
      quoted += c;
    }
  }
  return quoted + "\"";
}
}  // namespace

std::string toJson(const std::vector<ServedInstrument>& served) {
  std::string json = "[";
  for (std::size_t i = 0; i < served.size(); ++i) {
    if (i != 0) json += ", ";
    json += "{\"instrument\": " + jsonString(served[i].instrument) + ", \"tcp\": " + jsonString(served[i].tcp) +
            ", \"pty\": " + jsonString(served[i].pty) + "}";
  }
  return json + "]";
}

}  // namespace sb::devices::sim
