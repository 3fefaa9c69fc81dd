#pragma once
// Who this process is, and whether the holder of a session's lease still runs. Private to db/.

#include <string>

#include "db/records.h"

namespace sb::db::lease {

// This process as a lease names it.
SessionLease thisProcess(std::string startedUtc);

bool isThisProcess(const SessionLease& lease);

// True only when the holder is known to be gone: same host, and its PID does not exist or now
// belongs to a process started at another time (PID reuse). A lease of another host is never
// judged gone: this host cannot see its processes.
bool holderGone(const SessionLease& lease);

// "PID 1234 on host lab-pc since 2026-12-13T11:34:59.123Z"
std::string describe(const SessionLease& lease);

}  // namespace sb::db::lease
