#pragma once
// Device side of a simulated network link: a TCP listener (127.0.0.1 by default) that accepts
// one host at a time. A newly connecting host replaces the current one (a host reconnecting after
// its own timeout must not be locked out by a half-dead old connection). dropLink() closes the
// host's connection and stops listening (connects are refused, as with the bridge unplugged);
// restoreLink() listens again on the same port.
//
// Served event-driven (service()), a takeover is reported as the old host's hostLeft ("taken over
// by <new>") followed by the new host's hostArrived naming the old one; a host that half-closes
// is reported hostFinished and keeps its connection for the replies until closeHost().

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "devices/sim/device_endpoint.h"

namespace sb::devices::detail {
class Readiness;
struct PendingEvent;
}  // namespace sb::devices::detail

namespace sb::devices {

struct TcpListenerSettings {
  std::string bindAddress = "127.0.0.1";  // IPv4 literal
  std::uint16_t port = 0;                 // 0 = an ephemeral port, see port()

  Status validate() const;
};

class TcpListener final : public DeviceEndpoint {
 public:
  // InvalidArgument (bad address), Io (port in use ...).
  static Result<std::unique_ptr<TcpListener>> create(TcpListenerSettings settings);
  ~TcpListener() override;
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;

  std::uint16_t port() const { return port_; }  // the bound port, also when 0 was asked for
  std::string address() const override;         // "127.0.0.1:<port>"

  bool waitForHost(Nanos timeout) override;
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) override;
  Status writeAll(std::span<const std::uint8_t> data, Nanos timeout) override;
  void dropLink() override;
  Status restoreLink() override;
  bool linkUp() const override;
  int readinessFd() const override;
  void service(HostEvents& events) override;
  void closeHost(const std::string& host) override;

 private:
  explicit TcpListener(TcpListenerSettings settings);
  Status listenLocked();
  void acceptPendingLocked();  // replaces the client by a newly connected one, if any
  void closeClientLocked();
  void readClientLocked(std::vector<detail::PendingEvent>& events);
  void acceptEventsLocked(std::vector<detail::PendingEvent>& events);

  TcpListenerSettings settings_;
  std::uint16_t port_ = 0;
  mutable std::mutex mutex_;  // guards the fds; never held while sleeping
  int listenFd_ = -1;
  int clientFd_ = -1;
  std::unique_ptr<detail::Readiness> readiness_;
  bool eventDriven_ = false;  // service() was called: accepts happen there only, in order
  std::string peer_;          // the connected host, "127.0.0.1:PORT"
  bool finished_ = false;     // the host half-closed; no longer read
  std::string droppedPeer_;   // a host cut by dropLink(), still to be reported
};

}  // namespace sb::devices
