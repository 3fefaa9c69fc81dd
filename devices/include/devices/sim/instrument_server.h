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
// Connections: each host connection has its own line buffer here (only whole lines reach the
// instrument, so a half line left by a host that went away never joins the next host's command),
// and an ASCII instrument's replies go to the connection whose line asked for them. When that
// connection ends, the instrument's unsent replies are dropped (linkReset); a host that
// half-closes still gets the replies to the lines it sent before its connection is closed.
// A new TCP host taking the line over from a connected one is reported (onEvent) naming both.
//
// Event-driven: the thread sleeps in ppoll() on the endpoints' readiness descriptors until a host
// does something or the instrument's next output is due. With no host connected the instrument is
// not called at all (except for its own link events, see nextLinkEventAt()); the next host's
// arrival brings it up to date with linkReset(), so an idle served bench costs nothing.
//
// Threading: the serving thread is the instrument's one calling thread; with several instruments
// sharing a SimBench, pass the bench's mutex so that only one of them runs at a time (the
// sensor's exposures read the turntable). start()/stop() from the owning thread.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "analysis/result.h"
#include "devices/clock.h"
#include "devices/sim/device_endpoint.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument.h"

namespace sb::devices::sim {

class SimBench;

// A host's comings and goings, as the serving thread reports them.
struct ServerEvent {
  enum class Kind { HostConnected, HostLeft, TakenOver };
  Kind kind = Kind::HostConnected;
  std::string instrument;  // InstrumentServerOptions::name
  std::string endpoint;    // the endpoint's address: "127.0.0.1:5025", the pty symlink
  std::string host;        // the host concerned (TakenOver: the new one)
  std::string other;       // TakenOver: the host that lost the line; HostLeft: why it left
};
// "turntable: host 127.0.0.1:40002 took over 127.0.0.1:5025 from 127.0.0.1:40000 (which got EOF)".
std::string describe(const ServerEvent& event);
const char* toString(ServerEvent::Kind kind);  // "host_connected", "host_left", "host_takeover"

struct InstrumentServerOptions {
  std::string name = "instrument";  // for messages
  std::chrono::milliseconds writeTimeout{200};
  std::mutex* instrumentMutex = nullptr;  // held around every call into the instrument
  // Replies go to the connection that sent the last whole line (ASCII instruments); false for
  // an instrument that streams to every connected host (the sensor).
  bool repliesToSender = true;
  // The longest a half-closed host is kept for replies still due.
  std::chrono::milliseconds halfCloseLinger{1000};
  // Called from the serving thread, without the instrument mutex held; must not block for long.
  std::function<void(const ServerEvent&)> onEvent = nullptr;
};

class InstrumentServer {
 public:
  // Borrows the instrument and the clock (a real-time clock: SteadyClock), owns the endpoints.
  InstrumentServer(SimulatedInstrument& instrument, std::vector<std::unique_ptr<DeviceEndpoint>> endpoints,
                   Clock& clock, InstrumentServerOptions options = {});
  // Throws std::system_error when no eventfd can be had (setup).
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
  std::uint64_t takeovers() const { return takeovers_.load(); }

 private:
  struct Connection final : HostEvents {
    Connection(InstrumentServer& server, std::size_t index) : server_(server), index_(index) {}
    void hostArrived(const std::string& host, const std::string& replaced) override;
    void hostBytes(std::span<const std::uint8_t> bytes) override;
    void hostFinished() override;
    void hostLeft(const std::string& host, const std::string& why) override;

    InstrumentServer& server_;
    std::size_t index_;
    bool there = false;
    bool finished = false;  // half-closed: no more input, replies still go out
    std::optional<Nanos> lingerUntil;
    std::string host;
    std::string partial;           // this connection's unfinished line
    bool replacedWasLive = false;  // the host just taken over from was still served here
  };
  class EndpointsLink final : public LinkControl {
   public:
    explicit EndpointsLink(InstrumentServer& server) : server_(server) {}
    void dropLink() override;
    void restoreLink() override;

   private:
    InstrumentServer& server_;
  };
  void run();
  template <typename Call>
  void withInstrument(Call&& call);
  bool anyHost() const;
  void emit(ServerEvent::Kind kind, std::size_t index, const std::string& host, const std::string& other);
  void endConnection(std::size_t index);
  void produceAndSend();
  std::optional<Nanos> nextWake();

  SimulatedInstrument& instrument_;
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints_;
  Clock& clock_;
  InstrumentServerOptions options_;
  EndpointsLink link_{*this};
  std::atomic<bool> stopRequested_{false};
  std::atomic<std::uint64_t> hostConnects_{0};
  std::atomic<std::uint64_t> takeovers_{0};
  std::vector<std::unique_ptr<Connection>> connections_;  // one per endpoint
  std::optional<std::size_t> talker_;                     // the connection whose line was last handed on
  std::vector<std::uint8_t> out_;
  int wakeFd_ = -1;  // eventfd: stop() wakes the thread
  std::thread thread_;
};

// Where one served instrument listens, as `starbench sim --json` reports it.
struct ServedInstrument {
  std::string instrument;  // "turntable", "star_simulator", "sensor"
  std::string tcp;         // "127.0.0.1:PORT", empty when not served on TCP
  std::string pty;         // the stable symlink, empty when not served on a pty
};

// One instrument's endpoints where they differ from BenchServeOptions' defaults.
struct InstrumentEndpoints {
  std::string instrument;             // "turntable", "star_simulator", "sensor"
  std::optional<std::uint16_t> port;  // TCP port, 0 = ephemeral
  std::filesystem::path ptyLink;      // the pty's symlink; empty = the default
};

struct BenchServeOptions {
  bool tcp = true;
  bool pty = true;
  std::string bindAddress = "127.0.0.1";
  // TCP ports: 0 = ephemeral for every instrument; otherwise basePort, basePort+1, basePort+2 in
  // the order turntable, star_simulator, sensor.
  std::uint16_t basePort = 0;
  // Pty symlinks <ptyDirectory>/<instrument>; empty = defaultPtyLinkPath(<instrument>).
  std::filesystem::path ptyDirectory;
  std::vector<InstrumentEndpoints> endpoints;                 // per-instrument overrides of the above
  std::function<void(const ServerEvent&)> onEvent = nullptr;  // see InstrumentServerOptions
  // Instruments served in place of the bench's own (a FaultyInstrument wrapping it), by name; the
  // wrapper is borrowed, and its link drops act on that instrument's served endpoints.
  std::vector<std::pair<std::string, FaultyInstrument*>> wrapped;
};

// Serves every instrument of `bench` (turntable, star_simulator, and the sensor if attached),
// one thread each, all under bench.mutex(). The bench must run on a SteadyClock and outlive the
// returned servers; it is served until they are destroyed.
class BenchServer {
 public:
  // Io / InvalidArgument when an endpoint cannot be created (port in use, no pty ...), the
  // message naming the instrument. Serving ptys at their default place first removes the run
  // directories left by served simulators that died (removeStalePtyDirectories()).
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
