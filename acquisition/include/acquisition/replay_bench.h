#pragma once
// A stored session as a bench (`kind = "replay"`, docs/configuration.md "Replayed instruments"):
// the three instruments answer from the record, so the runner's own settling, sampling and
// validation see what they saw the first time.
//  - the turntable accepts the session's commanded moves (and the approach legs to them), takes
//    the recorded settle time and reports the recorded encoder readings; a move anywhere else is
//    refused (Errc::DeviceRefused) naming the angles and the position the session recorded next;
//  - the star simulator accepts the recorded magnitude and band and reports the recorded state;
//  - the sensor link returns the recorded frames of the position the turntable is at (samples,
//    their raw windows, health frames; frame-counter gaps between samples as star lists with no
//    star), its arrival times the recorded ones shifted onto the replay's clock, and the position's
//    recorded link counters and clock estimate (shifted likewise).
// Timing: positions start at their recorded offsets from the first one (the link holds a
// position's last frame until the next one's recorded start), so the session's times, and with
// them the analysis, come out equal. Approach legs take no time. A session whose recorded times
// run backwards (resumed on a fresh clock) is re-anchored there.
//
// Why in acquisition/: the instruments implement devices' interfaces and read db's replay source
// (db/replay_source.h); acquisition is the one library that links both (docs/architecture.md).
// Threading: the runner's thread, like every instrument.

#include <memory>
#include <string>

#include "acquisition/bench_config.h"
#include "analysis/result.h"
#include "db/replay_source.h"
#include "devices/clock.h"
#include "devices/star_sensor_link.h"
#include "devices/star_simulator.h"
#include "devices/turntable.h"

namespace sb::acq {

class ReplayBench {
 public:
  // Opens `storePath` read-only and reads session `session`'s positions. Borrows the clock (a
  // SimulatedClock, paced or not: the replay's time line). `bench` gives the axes' limits and
  // profiles. Errors: the store's (NotFound naming the file or the sessions it has), and
  // InvalidArgument for a session that recorded no complete position.
  static Result<std::unique_ptr<ReplayBench>> open(const std::string& storePath, db::SessionId session,
                                                   devices::Clock& clock, const BenchConfig& bench);
  ~ReplayBench();
  ReplayBench(const ReplayBench&) = delete;
  ReplayBench& operator=(const ReplayBench&) = delete;

  // Each handed out once (the wiring owns them); the bench must outlive them.
  std::unique_ptr<devices::Turntable> takeTurntable();
  std::unique_ptr<devices::StarSimulator> takeStarSimulator();
  std::unique_ptr<devices::StarSensorLink> takeSensor();

  const db::RecordedSession& recorded() const;
  // Positions replayed so far (their last frame delivered).
  std::size_t positionsReplayed() const;

  struct State;

 private:
  explicit ReplayBench(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace sb::acq
