#pragma once
// Wire-level fault injection: FaultyInstrument wraps any SimulatedInstrument and damages what it
// sends, as a bad cable, a slow controller or a flaky network bridge would: replies held back
// beyond the ICD's limit or never sent, dropped bytes, garbled bytes (for the sensor's binary
// stream also its sync word and length field), and link drops that stop all traffic for a while.
// Faults hit output "units" (a reply line of an ASCII instrument, a frame of the sensor stream),
// at a probability per unit, or at given unit / byte counts; all random choices come from one
// seeded source in the order the units are produced, so a seed reproduces the same damage.
//
// Instrument-level faults (turntable following error, lamp failure, over temperature) are not
// here: they are methods of the instruments themselves.
//
// Threading: as any instrument (one calling thread). The LinkControl it drives must accept calls
// from that thread.

#include <chrono>
#include <cstdint>
#include <deque>
#include <memory>
#include <optional>
#include <set>
#include <vector>

#include "analysis/random.h"
#include "analysis/result.h"
#include "devices/sim/instrument.h"

namespace sb::devices::sim {

// What a link drop does to the path the host sees (LoopbackTransport, or a served endpoint).
class LinkControl {
 public:
  virtual ~LinkControl() = default;
  virtual void dropLink() = 0;
  virtual void restoreLink() = 0;
};

enum class OutputFraming {
  Lines,         // ASCII instruments: a unit ends with LF
  SensorFrames,  // star-sensor-link.md: EB 90, type, u16 length N, N payload bytes, CRC-16
};

struct LinkDrop {
  Nanos at{0};
  Nanos duration{0};
};

struct FaultSettings {
  std::uint64_t seed = 1;
  OutputFraming framing = OutputFraming::Lines;

  // Per output unit.
  double delayProbability = 0.0;            // held back by `delay`
  std::chrono::microseconds delay{150000};  // beyond both ASCII ICDs' limits (50 / 100 ms)
  double dropUnitProbability = 0.0;         // never sent (the host times out)
  double garbleSyncProbability = 0.0;       // SensorFrames: one of the two sync bytes altered
  double garbleLengthProbability = 0.0;     // SensorFrames: the length field altered
  double linkDropProbability = 0.0;         // a link drop starts instead of sending the unit
  Nanos linkDropDuration = std::chrono::milliseconds(500);
  // Per output byte.
  double dropByteProbability = 0.0;
  double garbleByteProbability = 0.0;  // XOR with a random non-zero mask

  // At given counts (1-based: unit 1 is the first unit sent, byte 1 the first byte).
  std::set<std::uint64_t> delayUnits;
  std::set<std::uint64_t> dropUnits;
  std::set<std::uint64_t> garbleSyncUnits;
  std::set<std::uint64_t> garbleLengthUnits;
  std::set<std::uint64_t> dropBytes;
  std::set<std::uint64_t> garbleBytes;
  std::vector<LinkDrop> linkDrops;  // at given instants of the instrument's time line

  Status validate() const;  // InvalidArgument naming the field
};

struct FaultCounters {
  std::uint64_t units = 0;
  std::uint64_t unitsDelayed = 0;
  std::uint64_t unitsDropped = 0;
  std::uint64_t syncGarbled = 0;
  std::uint64_t lengthGarbled = 0;
  std::uint64_t bytesDropped = 0;
  std::uint64_t bytesGarbled = 0;
  std::uint64_t linkDrops = 0;
  std::uint64_t bytesLostInDrops = 0;  // both directions
  friend bool operator==(const FaultCounters&, const FaultCounters&) = default;
};

class FaultyInstrument final : public SimulatedInstrument {
 public:
  // Borrows `inner` (it must outlive this wrapper). Throws std::invalid_argument on bad settings.
  FaultyInstrument(SimulatedInstrument& inner, FaultSettings settings);

  // Where link drops act; without one a drop only silences the instrument. Borrowed.
  void attachLink(LinkControl* link) { link_ = link; }

  void receive(std::span<const std::uint8_t> bytes, Nanos now) override;
  void produce(Nanos now, std::vector<std::uint8_t>& out) override;
  std::optional<Nanos> nextOutputAt() const override;
  void linkReset(Nanos now) override;
  std::optional<Nanos> nextLinkEventAt() const override;

  bool linkUp() const { return !dropEndsAt_.has_value(); }
  const FaultCounters& counters() const { return counters_; }

 private:
  void updateLink(Nanos now);
  void startDrop(Nanos at, Nanos duration);
  void cutUnits(Nanos now);
  void emitUnit(std::vector<std::uint8_t> unit, Nanos now);
  bool draw(double probability);

  SimulatedInstrument& inner_;
  FaultSettings settings_;
  analysis::Random rng_;
  LinkControl* link_ = nullptr;
  std::vector<LinkDrop> scheduledDrops_;  // sorted by `at`, consumed from the front
  std::optional<Nanos> dropEndsAt_;
  std::vector<std::uint8_t> partial_;  // inner output not yet cut into a whole unit
  struct Pending {
    Nanos due{0};
    std::vector<std::uint8_t> bytes;
  };
  std::deque<Pending> queue_;
  std::uint64_t bytesSent_ = 0;  // bytes counted for dropBytes / garbleBytes
  FaultCounters counters_;
};

}  // namespace sb::devices::sim
