// Serving simulated instruments on ptys and TCP ports.

#include "devices/sim/instrument_server.h"

#include <fmt/format.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdio>
#include <system_error>
#include <utility>

#include "devices/ascii_line.h"
#include "devices/sim/pty_endpoint.h"
#include "devices/sim/sim_bench.h"
#include "devices/sim/tcp_listener.h"

namespace sb::devices::sim {

namespace {
// Whole lines only reach the instrument; a line longer than this is cut here (it is over the
// ICDs' 256-byte limit either way, CR included, so the instrument still refuses it as too long).
constexpr std::size_t kMaxPartialLine = ascii::kMaxLineBytes + 2;
}  // namespace

const char* toString(ServerEvent::Kind kind) {
  switch (kind) {
    case ServerEvent::Kind::HostConnected:
      return "host_connected";
    case ServerEvent::Kind::HostLeft:
      return "host_left";
    case ServerEvent::Kind::TakenOver:
      return "host_takeover";
  }
  return "?";
}

std::string describe(const ServerEvent& event) {
  switch (event.kind) {
    case ServerEvent::Kind::HostConnected:
      return fmt::format("{}: host {} connected on {}", event.instrument, event.host, event.endpoint);
    case ServerEvent::Kind::HostLeft:
      return fmt::format("{}: host {} left {} ({})", event.instrument, event.host, event.endpoint,
                         event.other);
    case ServerEvent::Kind::TakenOver:
      return fmt::format("{}: host {} took over {} from host {} (which got EOF)", event.instrument,
                         event.host, event.endpoint, event.other);
  }
  return event.instrument;
}

InstrumentServer::InstrumentServer(SimulatedInstrument& instrument,
                                   std::vector<std::unique_ptr<DeviceEndpoint>> endpoints, Clock& clock,
                                   InstrumentServerOptions options)
    : instrument_(instrument), endpoints_(std::move(endpoints)), clock_(clock), options_(std::move(options)) {
  for (std::size_t i = 0; i < endpoints_.size(); ++i)
    connections_.push_back(std::make_unique<Connection>(*this, i));
  wakeFd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  if (wakeFd_ < 0) throw std::system_error(errno, std::generic_category(), options_.name + ": eventfd");
}

InstrumentServer::~InstrumentServer() {
  stop();
  ::close(wakeFd_);
}

void InstrumentServer::start() {
  if (thread_.joinable()) return;
  stopRequested_ = false;
  thread_ = std::thread([this] { run(); });
}

void InstrumentServer::stop() {
  stopRequested_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = ::write(wakeFd_, &one, sizeof one);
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

template <typename Call>
void InstrumentServer::withInstrument(Call&& call) {
  if (options_.instrumentMutex != nullptr) {
    std::lock_guard lock(*options_.instrumentMutex);
    call();
  } else {
    call();
  }
}

bool InstrumentServer::anyHost() const {
  return std::any_of(connections_.begin(), connections_.end(), [](const auto& c) { return c->there; });
}

void InstrumentServer::emit(ServerEvent::Kind kind, std::size_t index, const std::string& host,
                            const std::string& other) {
  if (!options_.onEvent) return;
  options_.onEvent(ServerEvent{kind, options_.name, endpoints_[index]->address(), host, other});
}

void InstrumentServer::Connection::hostArrived(const std::string& arriving, const std::string& replaced) {
  const bool nobodyListened = !server_.anyHost();
  there = true;
  finished = false;
  lingerUntil.reset();
  host = arriving;
  partial.clear();
  ++server_.hostConnects_;
  // Nothing was produced while nobody listened: bring the instrument up to now without the
  // backlog (the sensor skips the frames nobody received).
  if (nobodyListened) server_.withInstrument([&] { server_.instrument_.linkReset(server_.clock_.now()); });
  // A host already finished here (half-closed, replies sent) was not taken over from.
  const bool tookOver = !replaced.empty() && replacedWasLive;
  replacedWasLive = false;
  if (!tookOver) {
    server_.emit(ServerEvent::Kind::HostConnected, index_, arriving, "");
  } else {
    ++server_.takeovers_;
    server_.emit(ServerEvent::Kind::TakenOver, index_, arriving, replaced);
  }
}

void InstrumentServer::Connection::hostBytes(std::span<const std::uint8_t> bytes) {
  if (!there || finished) return;
  std::string whole;
  for (const std::uint8_t byte : bytes) {
    if (byte == '\n') {
      whole += partial;
      whole += '\n';
      partial.clear();
    } else if (partial.size() < kMaxPartialLine) {
      partial += static_cast<char>(byte);
    }
  }
  if (whole.empty()) return;
  server_.talker_ = index_;
  const std::span<const std::uint8_t> lines(reinterpret_cast<const std::uint8_t*>(whole.data()),
                                            whole.size());
  server_.withInstrument([&] { server_.instrument_.receive(lines, server_.clock_.now()); });
}

void InstrumentServer::Connection::hostFinished() {
  if (!there) return;
  finished = true;
  partial.clear();  // a line the host never ended is not a command
  bool pending = false;
  server_.withInstrument([&] { pending = server_.instrument_.nextOutputAt().has_value(); });
  if (server_.talker_ == index_ && pending) {
    lingerUntil = server_.clock_.now() + std::chrono::duration_cast<Nanos>(server_.options_.halfCloseLinger);
    return;
  }
  server_.endpoints_[index_]->closeHost(host);
  server_.emit(ServerEvent::Kind::HostLeft, index_, host, "half-closed, nothing left to send");
  server_.endConnection(index_);
}

void InstrumentServer::Connection::hostLeft(const std::string& leaving, const std::string& why) {
  // A takeover is reported once, by the new host's arrival that follows.
  const bool takenOver = why.rfind("taken over", 0) == 0;
  replacedWasLive = takenOver && there && !finished;  // a half-closed host had finished
  if (!takenOver && there) server_.emit(ServerEvent::Kind::HostLeft, index_, leaving, why);
  if (there) server_.endConnection(index_);
}

void InstrumentServer::endConnection(std::size_t index) {
  Connection& c = *connections_[index];
  c.there = false;
  c.finished = false;
  c.lingerUntil.reset();
  c.host.clear();
  c.partial.clear();
  if (talker_ == index) {
    // The replies not yet sent were that host's: the next one must not get them.
    talker_.reset();
    withInstrument([&] { instrument_.linkReset(clock_.now()); });
  }
}

void InstrumentServer::produceAndSend() {
  const Nanos now = clock_.now();
  out_.clear();
  bool pending = false;
  const bool listened = anyHost();
  withInstrument([&] {
    // Only a link event is due: skip the output nobody would receive instead of computing it.
    if (!listened) instrument_.linkReset(now);
    instrument_.produce(now, out_);
    pending = instrument_.nextOutputAt().has_value();
  });
  if (!listened) return;
  for (std::size_t i = 0; i < connections_.size(); ++i) {
    Connection& c = *connections_[i];
    if (!c.there || out_.empty()) continue;
    if (options_.repliesToSender && talker_ && *talker_ != i) continue;
    if (auto sent = endpoints_[i]->writeAll(out_, options_.writeTimeout);
        !sent && sent.error().code == Errc::Disconnected) {
      endpoints_[i]->closeHost(c.host);
      emit(ServerEvent::Kind::HostLeft, i, c.host, sent.error().message);
      endConnection(i);
    }
  }
  for (std::size_t i = 0; i < connections_.size(); ++i) {
    Connection& c = *connections_[i];
    if (!c.there || !c.finished) continue;
    const bool due = talker_ == i && pending && c.lingerUntil && now < *c.lingerUntil;
    if (due) continue;
    endpoints_[i]->closeHost(c.host);
    emit(ServerEvent::Kind::HostLeft, i, c.host, "half-closed, replies sent");
    endConnection(i);
  }
}

std::optional<Nanos> InstrumentServer::nextWake() {
  std::optional<Nanos> wake;
  auto earliest = [&](std::optional<Nanos> at) {
    if (at && (!wake || *at < *wake)) wake = at;
  };
  const bool listened = anyHost();
  withInstrument([&] {
    earliest(instrument_.nextLinkEventAt());
    if (listened) earliest(instrument_.nextOutputAt());
  });
  for (const auto& c : connections_) earliest(c->lingerUntil);
  return wake;
}

void InstrumentServer::run() {
  std::vector<pollfd> fds(endpoints_.size() + 1);
  for (std::size_t i = 0; i < endpoints_.size(); ++i)
    fds[i] = pollfd{endpoints_[i]->readinessFd(), POLLIN, 0};
  fds.back() = pollfd{wakeFd_, POLLIN, 0};
  // Whatever happened before the thread started (a host already connected) is picked up first.
  for (std::size_t i = 0; i < endpoints_.size(); ++i) endpoints_[i]->service(*connections_[i]);
  while (!stopRequested_) {
    const std::optional<Nanos> wake = nextWake();
    timespec timeout{};
    if (wake) {
      const Nanos left = std::max(*wake - clock_.now(), Nanos{0});
      timeout.tv_sec = static_cast<time_t>(left.count() / 1'000'000'000);
      timeout.tv_nsec = static_cast<long>(left.count() % 1'000'000'000);
    }
    for (auto& p : fds) p.revents = 0;
    const int ready = ::ppoll(fds.data(), fds.size(), wake ? &timeout : nullptr, nullptr);
    if (stopRequested_) break;
    if (ready > 0) {
      for (std::size_t i = 0; i < endpoints_.size(); ++i) {
        if (fds[i].revents != 0) endpoints_[i]->service(*connections_[i]);
      }
      if (fds.back().revents != 0) {
        std::uint64_t count = 0;
        [[maybe_unused]] const ssize_t n = ::read(wakeFd_, &count, sizeof count);
      }
    }
    const std::optional<Nanos> due = nextWake();
    if (due && *due <= clock_.now()) produceAndSend();
  }
}

// ---------------------------------------------------------------------------------------------

BenchServer::~BenchServer() {
  stop();
}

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
  if (options.pty && options.ptyDirectory.empty()) removeStalePtyDirectories();
  std::uint16_t port = options.basePort;
  for (const NamedInstrument& named : bench.instruments()) {
    const InstrumentEndpoints* own = nullptr;
    for (const auto& e : options.endpoints) {
      if (e.instrument == named.name) own = &e;
    }
    std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
    ServedInstrument where{named.name, "", ""};
    if (options.tcp) {
      const std::uint16_t wanted = own != nullptr && own->port ? *own->port : port;
      auto listener = TcpListener::create(TcpListenerSettings{options.bindAddress, wanted});
      if (!listener) {
        return fail(listener.error().code,
                    fmt::format("{}: cannot listen on {}:{}: {}", named.name, options.bindAddress, wanted,
                                listener.error().message));
      }
      where.tcp = (*listener)->address();
      endpoints.push_back(std::move(*listener));
      if (port != 0) ++port;
    }
    if (options.pty) {
      std::filesystem::path link =
          options.ptyDirectory.empty() ? defaultPtyLinkPath(named.name) : options.ptyDirectory / named.name;
      if (own != nullptr && !own->ptyLink.empty()) link = own->ptyLink;
      const unsigned baud = named.name == "turntable"        ? 115200u
                            : named.name == "star_simulator" ? 9600u
                                                             : 921600u;
      auto pty = PtyEndpoint::create(PtySettings{link, baud});
      if (!pty) {
        return fail(pty.error().code, fmt::format("{}: cannot create a pty at {}: {}", named.name,
                                                  link.string(), pty.error().message));
      }
      where.pty = (*pty)->address();
      endpoints.push_back(std::move(*pty));
    }
    if (endpoints.empty())
      return fail(Errc::InvalidArgument, named.name + ": neither TCP nor a pty to serve on");
    InstrumentServerOptions serverOptions;
    serverOptions.name = named.name;
    serverOptions.instrumentMutex = &bench.mutex();
    serverOptions.repliesToSender = named.name != "sensor";
    serverOptions.onEvent = options.onEvent;
    FaultyInstrument* faulty = nullptr;
    for (const auto& [name, wrapper] : options.wrapped) {
      if (name == named.name) faulty = wrapper;
    }
    SimulatedInstrument& instrument = faulty != nullptr ? *faulty : *named.instrument;
    served->servers_.push_back(
        std::make_unique<InstrumentServer>(instrument, std::move(endpoints), bench.clock(), serverOptions));
    if (faulty != nullptr) faulty->attachLink(&served->servers_.back()->linkControl());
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
    json += "{\"instrument\": " + jsonString(served[i].instrument) +
            ", \"tcp\": " + jsonString(served[i].tcp) + ", \"pty\": " + jsonString(served[i].pty) + "}";
  }
  return json + "]";
}

}  // namespace sb::devices::sim
