#pragma once
// A step of a campaign: its value, or the fault that stopped it (the fault policy decides what
// follows: acquisition/fault_policy.h). Shared by the runner's units (runner.cpp,
// position_motion.cpp); not a public type.

#include <utility>

#include "acquisition/fault_policy.h"
#include "analysis/result.h"

namespace sb::acq {

template <class T>
using Step = tl::expected<T, Fault>;

inline tl::unexpected<Fault> fault(Device device, Operation operation, Error error) {
  return tl::unexpected<Fault>(Fault{device, operation, std::move(error)});
}

}  // namespace sb::acq
