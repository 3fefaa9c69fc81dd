#include "lease.h"

#include <fmt/format.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <fstream>
#include <sstream>

namespace sb::db::lease {
namespace {

std::string hostName() {
  std::array<char, 256> name{};
  if (::gethostname(name.data(), name.size() - 1) != 0) return "unknown";
  return std::string(name.data());
}

// Field 22 of /proc/PID/stat (starttime, clock ticks after boot): with the PID it names one
// process for the life of the machine. "" where /proc cannot tell.
std::string processStartTicks(std::int64_t pid) {
  std::ifstream in(fmt::format("/proc/{}/stat", pid));
  std::string line;
  if (!std::getline(in, line)) return {};
  const auto close = line.rfind(')');  // the command name may itself hold spaces and parentheses
  if (close == std::string::npos) return {};
  std::istringstream fields(line.substr(close + 1));
  std::string field;
  for (int index = 3; index <= 22; ++index) {
    if (!(fields >> field)) return {};
  }
  return field;
}

}  // namespace

SessionLease thisProcess(std::string startedUtc) {
  const std::int64_t pid = ::getpid();
  return SessionLease{pid, hostName(), std::move(startedUtc), processStartTicks(pid)};
}

bool isThisProcess(const SessionLease& lease) {
  if (lease.pid != ::getpid() || lease.host != hostName()) return false;
  // A PID is reused (a container's PID 1 on every start): the same process only if it started
  // when the lease's holder did.
  return lease.processStart.empty() || lease.processStart == processStartTicks(lease.pid);
}

bool holderGone(const SessionLease& lease) {
  if (lease.host != hostName()) return false;
  if (lease.pid == ::getpid()) return !isThisProcess(lease);
  if (lease.pid <= 0) return true;
  if (::kill(static_cast<pid_t>(lease.pid), 0) != 0 && errno == ESRCH) return true;
  // It exists (EPERM too: another user's process). The same process only if it started when the
  // lease's holder did.
  if (lease.processStart.empty()) return false;
  const std::string now = processStartTicks(lease.pid);
  return !now.empty() && now != lease.processStart;
}

std::string describe(const SessionLease& lease) {
  return fmt::format("PID {} on host {} since {}", lease.pid, lease.host, lease.startedUtc);
}

}  // namespace sb::db::lease
