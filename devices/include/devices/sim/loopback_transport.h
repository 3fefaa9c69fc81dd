#pragma once
// An in-process link from a host driver to a simulated instrument, on an injected clock. Bytes
// the host writes reach instrument.receive() at clock.now(); a read returns what the instrument
// has due, and when nothing is due yet it sleeps the clock straight to the instrument's next
// output (or to the read's timeout). On a SimulatedClock a whole campaign therefore runs faster
// than real time and reproduces bit for bit; on a SteadyClock it behaves as a real link.
//
// Also a LinkControl, so a FaultyInstrument's link drop breaks it as a pulled cable would: reads
// and writes say Disconnected, open() is refused until the link is restored, and the host
// recovers with close() + open().
//
// Threading: the host's one thread (the instrument's calling thread, instrument.h).

#include <cstdint>
#include <deque>
#include <string>
#include <vector>

#include "devices/clock.h"
#include "devices/sim/fault_injection.h"
#include "devices/sim/instrument.h"
#include "devices/transport.h"

namespace sb::devices::sim {

class LoopbackTransport final : public ByteTransport, public LinkControl {
 public:
  // Borrows both; they must outlive the transport.
  LoopbackTransport(SimulatedInstrument& instrument, Clock& clock, std::string name = "instrument");

  Status open() override;  // a re-open after close() is a link reset for the instrument
  void close() override;
  bool isOpen() const override { return open_; }
  Result<std::size_t> read(std::span<std::uint8_t> buffer, Nanos timeout) override;
  Status writeAll(std::span<const std::uint8_t> data, Nanos timeout) override;
  void discardInput() override;
  std::string describe() const override { return "loopback " + name_; }

  void dropLink() override;
  void restoreLink() override;
  bool linkUp() const { return linkUp_; }

 private:
  std::size_t take(std::span<std::uint8_t> buffer);
  void collect();

  SimulatedInstrument& instrument_;
  Clock& clock_;
  std::string name_;
  bool open_ = false;
  bool everOpened_ = false;
  bool broken_ = false;  // the link dropped while open: Disconnected until close() + open()
  bool linkUp_ = true;
  std::deque<std::uint8_t> pending_;    // produced, not yet read
  std::vector<std::uint8_t> produced_;  // one collect()'s bytes; kept so that it allocates once
};

}  // namespace sb::devices::sim
