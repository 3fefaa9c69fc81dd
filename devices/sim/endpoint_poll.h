#pragma once
// Private to devices/sim: the time slicing shared by the device-side endpoints. They wait in
// short slices so that dropLink()/restoreLink() from another thread take effect within one slice
// and no call ever sleeps past its deadline.

#include <algorithm>
#include <chrono>

#include "devices/clock.h"

namespace sb::devices::detail {

inline constexpr std::chrono::milliseconds kEndpointSlice{5};

class Deadline {
 public:
  explicit Deadline(Nanos timeout) : end_(std::chrono::steady_clock::now() + std::max(timeout, Nanos{0})) {}
  bool passed() const { return std::chrono::steady_clock::now() >= end_; }
  // The next slice in milliseconds for poll(): at most kEndpointSlice, 0 once the deadline passed.
  int sliceMs() const {
    const auto left = std::chrono::ceil<std::chrono::milliseconds>(end_ - std::chrono::steady_clock::now());
    return static_cast<int>(std::clamp(left, std::chrono::milliseconds{0}, kEndpointSlice).count());
  }
  Nanos sliceNs() const { return std::chrono::milliseconds{sliceMs()}; }

 private:
  std::chrono::steady_clock::time_point end_;
};

}  // namespace sb::devices::detail
