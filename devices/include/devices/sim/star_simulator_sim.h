#pragma once
// The simulated single-star simulator: the device side of ../shared/protocols/star-simulator.md,
// byte for byte, over a plain light model.
//
// Light model (StarLightModel): the lamp's output is a piecewise history of "epochs" (each
// LAMP/MAG/BAND change or fault starts one). Within an epoch the presented magnitude relaxes
// exponentially from where it was to the commanded value, reaching it (to 0.001 mv) when the
// epoch's settle time is over; "output stable" is set from then on. An optional slow flux drift
// (a few incommensurate sinusoids, seeded phases) gives the ICD's "better than 0.5 % over an
// hour". The line link, error queue and reply queue are AsciiInstrument's.
// docs/simulated-instruments.md lists every choice made where the ICD is silent.
//
// Time: calls carry non-decreasing `now` from one thread (instrument.h); light queries at an
// earlier instant (the sensor's exposures) are answered from a bounded history.

#include <chrono>
#include <cstdint>
#include <deque>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "analysis/random.h"
#include "devices/clock.h"
#include "devices/sim/ascii_instrument.h"
#include "devices/sim/bench_truth.h"
#include "devices/star_simulator.h"

namespace sb::devices::star_simulator_codec {
struct Command;
}

namespace sb::devices::sim {

struct StarSimulatorSimSettings {
  std::string vendor = "StarBench";
  std::string model = "SS-1-SIM";
  std::string serial = "SIM0002";
  std::string firmware = "1.0.0";
  std::uint64_t seed = 2;
  std::chrono::microseconds replyLatency{5000};  // below star_simulator_icd::kReplyTimeout (also *RST)
  // Settling after LAMP ON or a change of MAG/BAND: settleTime plus a uniform extra in
  // [0, settleJitter), never more than the ICD's star_simulator_icd::kMaxSettle.
  std::chrono::milliseconds settleTime{2000};
  std::chrono::milliseconds settleJitter{0};
  // The lamp lights this many magnitudes fainter and brightens to the commanded value.
  double warmupMagnitudeOffset = 1.5;
  // A fixed calibration offset of the presented magnitude (ICD accuracy: +-0.05 mv).
  double magnitudeOffset = 0.0;
  // 1-sigma relative flux drift over an hour (ICD: < 0.005); 0 = perfectly steady.
  double fluxStabilitySigma = 0.0;
  // Over temperature clears on *RST only after the source has cooled for this long.
  std::chrono::milliseconds coolDown{30000};

  Status validate() const;  // InvalidArgument naming the field
};

class StarSimulatorSim final : public AsciiInstrument {
 public:
  explicit StarSimulatorSim(StarSimulatorSimSettings settings = {});

  // The light presented at t (for BenchTruth and tests).
  StarLight lightAt(Nanos t) const;
  StarSimulatorStatus statusAt(Nanos t) const;
  double commandedMagnitude() const { return magnitudeCenti_ / 100.0; }
  SpectralBand band() const { return band_; }

  // Instrument-level faults, at `now`.
  // The source stops lighting: lamp off, bit 2 set, LAMP ON refused with 301 until *RST.
  void injectLampFailure(Nanos now);
  // The lamp is switched off, bit 3 set, LAMP ON refused with 302; *RST clears it only once
  // settings.coolDown has passed since this call.
  void injectOverTemperature(Nanos now);
  // The same at a later instant (the bench file's lamp_failure_at_ms / over_temperature_at_ms):
  // the light is dark from `at` on (lightAt says so at once); the lamp state, the status bits and
  // the refusals follow with the first command at or after `at`.
  void scheduleLampFailure(Nanos at);
  void scheduleOverTemperature(Nanos at);
  // Changes the settle time of later changes (ICD: 5.0 s at most; longer is clamped to 5.0 s).
  void setSettleTime(std::chrono::milliseconds settle);

 private:
  struct Epoch {
    Nanos from{0};
    bool lit = false;
    double startMagnitude = 4.0;   // presented at `from`
    double targetMagnitude = 4.0;  // commanded
    SpectralBand band;
    Nanos stableAt{0};  // lit epochs: settled from here on
  };
  const Epoch& epochAt(Nanos t) const;
  double presentedMagnitude(const Epoch& epoch, Nanos t) const;
  double fluxDriftMagnitude(Nanos t) const;
  void startEpoch(Nanos now, bool settle, bool fromDark);
  Nanos drawSettle();
  std::optional<Answer> answer(std::string_view line, Nanos now) override;
  std::string execute(const star_simulator_codec::Command& command, Nanos now);
  // The scheduled faults due by `now`, before received bytes are handled.
  void advance(Nanos now) override { applyDueFaults(now); }
  void applyDueFaults(Nanos now);
  bool darkByScheduledFault(Nanos t) const;

  StarSimulatorSimSettings settings_;
  analysis::Random rng_;
  std::vector<double> driftPhasesRad_;
  bool lampOn_ = false;
  bool lampFailure_ = false;
  bool overTemperature_ = false;
  Nanos cooledAt_{0};
  int magnitudeCenti_ = 400;
  SpectralBand band_;
  std::deque<Epoch> history_;
  std::vector<Nanos> pendingLampFailures_;      // scheduled, not yet applied; sorted
  std::vector<Nanos> pendingOverTemperatures_;  // the same
};

}  // namespace sb::devices::sim
