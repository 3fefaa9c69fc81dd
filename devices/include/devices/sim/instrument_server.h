#pragma once
// Serving simulated instruments to real host drivers: a thread per instrument moves bytes between
// device-side endpoints (a pty with a stable symlink, a TCP listener on 127.0.0.1) and the
// instrument, on the steady clock. A host may close and re-open its end at any time (the
// instrument gets linkReset()); dropLink()/restoreLink() on an endpoint simulate a pulled cable.
//
// One instrument may be served on several endpoints at once (the turntable controller's serial
// port and its TCP port 5025 carry the same byte stream): host bytes from any endpoint go in, the
// instrument's bytes go out to every endpoint a host has open.
//
// Threading: the serving thread is the instrument's one calling thread; with several instruments
// sharing a SimBench, pass the bench's mutex so that only one of them runs at a time (the
// sensor's exposures read the turntable). start()/stop() from the owning thread.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "analysis/result.h"
#include "devices/clock.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument.h"
#include "devices/transport.h"

namespace sb::devices::sim {

class SimBench;

struct InstrumentServerOptions {
  std::string name = "instrument";           // for messages
  std::chrono::microseconds pollInterval{1000};  // the longest the thread waits between checks
  std::chrono::milliseconds writeTimeout{200};
  std::mutex* instrumentMutex = nullptr;     // held around every call into the instrument
};

class InstrumentServer {
 public:
  // Borrows the instrument and the clock (a real-time clock: SteadyClock), owns the endpoints.
  InstrumentServer(SimulatedInstrument& instrument, std::vector<std::unique_ptr<DeviceEndpoint>> endpoints,
                   Clock& clock, InstrumentServerOptions options = {});
  ~InstrumentServer();  // stops the thread
  InstrumentServer(const InstrumentServer&) = delete;
  InstrumentServer& operator=(const InstrumentServer&) = delete;

  void start();
  void stop();  // returns once the thread has ended; idempotent
  bool running() const { return thread_.joinable(); }

  std::size_t endpointCount() const { return endpoints_.size(); }
  DeviceEndpoint& endpoint(std::size_t i) { return *endpoints_.at(i); }

  // Link drops of a FaultyInstrument served here act on every endpoint of this server.
  LinkControl& linkControl() { return link_; }

  std::uint64_t hostConnects() const { return hostConnects_.load(); }

 private:
  class EndpointsLink final : public LinkControl {
   public:
    explicit EndpointsLink(InstrumentServer& server) : server_(server) {}
    void dropLink() override;
    void restoreLink() override;

   private:
    InstrumentServer& server_;
  };
  void run();

  SimulatedInstrument& instrument_;
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints_;
  Clock& clock_;
  InstrumentServerOptions options_;
  EndpointsLink link_{*this};
  std::atomic<bool> stopRequested_{false};
  std::atomic<std::uint64_t> hostConnects_{0};
  std::thread thread_;
};

// Where one served instrument listens, as `starbench sim --json` reports it.
struct ServedInstrument {
  std::string instrument;  // "turntable", "star_simulator", "sensor"
  std::string tcp;         // "127.0.0.1:PORT", empty when not served on TCP
  std::string pty;         // the stable symlink, empty when not served on a pty
};

struct BenchServeOptions {
  bool tcp = true;
  bool pty = true;
  // TCP ports: 0 = ephemeral for every instrument; otherwise basePort, basePort+1, basePort+2 in
  // the order turntable, star_simulator, sensor.
  std::uint16_t basePort = 0;
  // Pty symlinks <ptyDirectory>/<instrument>; empty = defaultPtyLinkPath(<instrument>).
  std::filesystem::path ptyDirectory;
  std::chrono::microseconds pollInterval{1000};
};

// Serves every instrument of `bench` (turntable, star_simulator, and the sensor if attached),
// one thread each, all under bench.mutex(). The bench must run on a SteadyClock and outlive the
// returned servers; it is served until they are destroyed.
class BenchServer {
 public:
  // Io / InvalidArgument when an endpoint cannot be created (port in use, no pty ...).
  static Result<std::unique_ptr<BenchServer>> start(SimBench& bench, const BenchServeOptions& options);
  ~BenchServer();
  const std::vector<ServedInstrument>& listening() const { return listening_; }
  InstrumentServer* server(const std::string& instrument);
  void stop();

 private:
  BenchServer() = default;
  std::vector<ServedInstrument> listening_;
  std::vector<std::unique_ptr<InstrumentServer>> servers_;
};

// `[{"instrument": "turntable", "tcp": "127.0.0.1:5025", "pty": "/tmp/..."}, ...]` (one object per
// instrument; an empty address is written as null).
std::string toJson(const std::vector<ServedInstrument>& served);

}  // namespace sb::devices::sim
