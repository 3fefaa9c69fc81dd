#pragma once
// Device side of a simulated serial link: a pseudo-terminal pair whose master end the simulated
// instrument reads and writes, and whose slave end the host opens as if it were /dev/ttyUSB0,
// through a STABLE symlink (e.g. /tmp/starbench-<pid>/turntable -> /dev/pts/7). A simulated
// link drop closes the pair; restoreLink() opens a new one and re-points the symlink, so the
// host reopens the same name, as it would after a USB adapter came back.
//
// Served event-driven (service()): while no host has the slave open the master is not watched
// (it reports a hang-up for as long as nobody holds the slave); an inotify watch on the slave
// device reports the next open instead, also one that follows a close too quickly for the
// master to show it.

#include <filesystem>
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

// /tmp/starbench-<pid>/<name>: one directory per process, so parallel test runs never collide.
std::filesystem::path defaultPtyLinkPath(const std::string& name);

// Removes the directories /tmp/starbench-<pid> of processes that no longer run (a served
// simulator killed with SIGKILL cannot remove its own); a running process's are left alone, and
// only directories of this user are touched. Returns how many were removed.
std::size_t removeStalePtyDirectories();

struct PtySettings {
  std::filesystem::path linkPath;  // the name the host opens; its directory is created if missing
  unsigned baudRate = 115200;      // recorded on the slave's termios (a pty ignores it)

  Status validate() const;
};

class PtyEndpoint final : public DeviceEndpoint {
 public:
  // Io if no pty can be allocated, Io/Permission if the symlink cannot be made.
  static Result<std::unique_ptr<PtyEndpoint>> create(PtySettings settings);
  ~PtyEndpoint() override;  // closes the master, removes the symlink (and its directory if empty)
  PtyEndpoint(const PtyEndpoint&) = delete;
  PtyEndpoint& operator=(const PtyEndpoint&) = delete;

  std::string address() const override;  // the symlink path
  std::string slavePath() const;         // the /dev/pts/N it points at now ("" while dropped)
  unsigned baudRate() const { return settings_.baudRate; }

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
  explicit PtyEndpoint(PtySettings settings);
  Status openPairLocked();
  void closePairLocked();
  void hostGoneLocked(std::vector<detail::PendingEvent>& events, const std::string& why);

  PtySettings settings_;
  mutable std::mutex mutex_;  // guards the fields below; never held while sleeping
  int masterFd_ = -1;
  std::string slavePath_;
  std::unique_ptr<detail::Readiness> readiness_;
  int inotifyFd_ = -1;
  int watch_ = -1;            // inotify watch on slavePath_
  bool hostThere_ = false;    // as last reported by service()
  bool droppedHost_ = false;  // a host cut by dropLink(), still to be reported
};

}  // namespace sb::devices
