#pragma once
// The time line every device, driver and runner reads. Injected, never global, so that an
// in-process simulated bench can run on simulated time (faster than real time, bit-reproducible)
// while served instruments and real hardware run on the steady clock.

#include <atomic>
#include <chrono>
#include <thread>

namespace sb::devices {

using Nanos = std::chrono::nanoseconds;

class Clock {
 public:
  virtual ~Clock() = default;
  // Time since the clock's own epoch. Monotonic.
  virtual Nanos now() const = 0;
  // Blocks the caller (real clock) or advances time (simulated clock).
  virtual void sleepFor(Nanos duration) = 0;
  void sleepUntil(Nanos t) {
    const Nanos current = now();
    if (t > current) sleepFor(t - current);
  }
};

class SteadyClock final : public Clock {
 public:
  SteadyClock() : epoch_(std::chrono::steady_clock::now()) {}
  Nanos now() const override {
    return std::chrono::duration_cast<Nanos>(std::chrono::steady_clock::now() - epoch_);
  }
  void sleepFor(Nanos duration) override { std::this_thread::sleep_for(duration); }

 private:
  std::chrono::steady_clock::time_point epoch_;
};

// Simulated time: sleeping advances the clock at once. Thread-safe; with several threads the
// advance is the sum of everyone's sleeps, so in-process simulated benches use one thread.
class SimulatedClock final : public Clock {
 public:
  explicit SimulatedClock(Nanos start = Nanos{0}) : now_(start.count()) {}
  Nanos now() const override { return Nanos{now_.load(std::memory_order_acquire)}; }
  void sleepFor(Nanos duration) override {
    if (duration.count() > 0) now_.fetch_add(duration.count(), std::memory_order_acq_rel);
  }

 private:
  std::atomic<Nanos::rep> now_;
};

}  // namespace sb::devices
