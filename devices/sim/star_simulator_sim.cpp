// The simulated star simulator: star-simulator.md's command set over a settling light model.

#include "devices/sim/star_simulator_sim.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <utility>

#include "devices/star_simulator_codec.h"
#include "devices/star_simulator_icd.h"

namespace sb::devices::sim {

namespace sp = star_simulator_codec;
namespace icd = star_simulator_icd;

namespace {

constexpr std::size_t kHistoryDepth = 256;
// The transient has decayed to e^-7 (< 0.1 %) of its step when the settle time is over.
constexpr double kSettleTimeConstants = 7.0;
// Incommensurate drift periods (seconds): slow enough to matter over an hour's campaign.
constexpr double kDriftPeriodsS[] = {420.0, 1030.0, 2470.0, 3530.0};

double seconds(Nanos d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

Status StarSimulatorSimSettings::validate() const {
  auto bad = [](const std::string& what) {
    return fail(Errc::InvalidArgument, "star simulator simulator: " + what);
  };
  if (!ascii::readIdentity(vendor + "," + model + "," + serial + "," + firmware)) {
    return bad("identity fields must be non-empty printable text without commas or quotes");
  }
  if (replyLatency.count() < 0 || replyLatency >= icd::kReplyTimeout) {
    return bad(fmt::format("replyLatency must be within 0 .. {} ms (the ICD's reply limit)",
                           icd::kReplyTimeout.count()));
  }
  if (settleTime.count() < 0 || settleTime > icd::kMaxSettle) {
    return bad(fmt::format("settleTime must be within 0 .. {} ms", icd::kMaxSettle.count()));
  }
  if (settleJitter.count() < 0 || settleTime + settleJitter > icd::kMaxSettle) {
    return bad(fmt::format("settleJitter must be >= 0 with settleTime + settleJitter <= {} ms",
                           icd::kMaxSettle.count()));
  }
  if (!(warmupMagnitudeOffset >= 0.0 && warmupMagnitudeOffset <= 10.0)) {
    return bad("warmupMagnitudeOffset must be within 0 .. 10 mv");
  }
  if (!(std::abs(magnitudeOffset) <= 0.05))
    return bad("magnitudeOffset must be within +-0.05 mv (ICD accuracy)");
  if (!(fluxStabilitySigma >= 0.0 && fluxStabilitySigma <= 0.05)) {
    return bad("fluxStabilitySigma must be within 0 .. 0.05");
  }
  if (coolDown.count() < 0) return bad("coolDown must not be negative");
  return {};
}

namespace {
StarSimulatorSimSettings checked(StarSimulatorSimSettings settings) {
  if (auto ok = settings.validate(); !ok) throw std::invalid_argument(ok.error().message);
  return settings;
}
}  // namespace

StarSimulatorSim::StarSimulatorSim(StarSimulatorSimSettings settings)
    : AsciiInstrument(sp::kDialect, settings.replyLatency),
      settings_(checked(std::move(settings))),
      rng_(settings_.seed) {
  analysis::Random phases = rng_.split(1);
  for (std::size_t i = 0; i < std::size(kDriftPeriodsS); ++i) {
    driftPhasesRad_.push_back(phases.uniform(0.0, 2.0 * std::numbers::pi));
  }
  history_.push_back(Epoch{Nanos{0}, false, 4.0, 4.0, band_, Nanos{0}});
}

void StarSimulatorSim::setSettleTime(std::chrono::milliseconds settle) {
  settings_.settleTime = std::clamp(settle, std::chrono::milliseconds{0}, icd::kMaxSettle);
  settings_.settleJitter = std::min(settings_.settleJitter, icd::kMaxSettle - settings_.settleTime);
}

const StarSimulatorSim::Epoch& StarSimulatorSim::epochAt(Nanos t) const {
  for (auto it = history_.rbegin(); it != history_.rend(); ++it) {
    if (it->from <= t) return *it;
  }
  return history_.front();
}

double StarSimulatorSim::presentedMagnitude(const Epoch& epoch, Nanos t) const {
  const Nanos settle = epoch.stableAt - epoch.from;
  if (settle.count() <= 0 || t >= epoch.stableAt + 10 * settle) return epoch.targetMagnitude;
  const double tauS = seconds(settle) / kSettleTimeConstants;
  const double sinceS = std::max(0.0, seconds(t - epoch.from));
  return epoch.targetMagnitude + (epoch.startMagnitude - epoch.targetMagnitude) * std::exp(-sinceS / tauS);
}

double StarSimulatorSim::fluxDriftMagnitude(Nanos t) const {
  if (settings_.fluxStabilitySigma == 0.0) return 0.0;
  // N sinusoids of equal amplitude a have an rms of a sqrt(N/2).
  const double amplitude =
      settings_.fluxStabilitySigma * std::sqrt(2.0 / static_cast<double>(std::size(kDriftPeriodsS)));
  const double tS = seconds(t);
  double relative = 0.0;
  for (std::size_t i = 0; i < std::size(kDriftPeriodsS); ++i) {
    relative += amplitude * std::sin(2.0 * std::numbers::pi * tS / kDriftPeriodsS[i] + driftPhasesRad_[i]);
  }
  return -2.5 * std::log10(1.0 + relative);
}

StarLight StarSimulatorSim::lightAt(Nanos t) const {
  const Epoch& epoch = epochAt(t);
  StarLight light;
  light.lit = epoch.lit && !darkByScheduledFault(t);
  light.magnitude = light.lit
                        ? presentedMagnitude(epoch, t) + settings_.magnitudeOffset + fluxDriftMagnitude(t)
                        : epoch.targetMagnitude;
  light.bandLoNm = epoch.band.loNm;
  light.bandHiNm = epoch.band.hiNm;
  return light;
}

StarSimulatorStatus StarSimulatorSim::statusAt(Nanos t) const {
  StarSimulatorStatus status;
  status.lampOn = lampOn_;
  status.outputStable = lampOn_ && epochAt(t).lit && t >= epochAt(t).stableAt;
  status.lampFailure = lampFailure_;
  status.overTemperature = overTemperature_;
  return status;
}

Nanos StarSimulatorSim::drawSettle() {
  Nanos settle = std::chrono::duration_cast<Nanos>(settings_.settleTime);
  if (settings_.settleJitter.count() > 0) {
    settle += Nanos{static_cast<Nanos::rep>(rng_.uniform(
        0.0, static_cast<double>(std::chrono::duration_cast<Nanos>(settings_.settleJitter).count())))};
  }
  return std::min(settle, std::chrono::duration_cast<Nanos>(icd::kMaxSettle));
}

void StarSimulatorSim::startEpoch(Nanos now, bool settle, bool fromDark) {
  const Epoch& previous = epochAt(now);
  const double target = magnitudeCenti_ / 100.0;
  Epoch epoch;
  epoch.from = now;
  epoch.lit = lampOn_;
  epoch.targetMagnitude = target;
  epoch.startMagnitude = fromDark ? target + settings_.warmupMagnitudeOffset
                                  : (previous.lit ? presentedMagnitude(previous, now) : target);
  epoch.band = band_;
  epoch.stableAt = settle && lampOn_ ? now + drawSettle() : now;
  history_.push_back(epoch);
  while (history_.size() > kHistoryDepth) history_.pop_front();
}

void StarSimulatorSim::injectLampFailure(Nanos now) {
  lampFailure_ = true;
  if (lampOn_) {
    lampOn_ = false;
    startEpoch(now, false, false);
  }
}

void StarSimulatorSim::injectOverTemperature(Nanos now) {
  overTemperature_ = true;
  cooledAt_ = now + std::chrono::duration_cast<Nanos>(settings_.coolDown);
  if (lampOn_) {
    lampOn_ = false;
    startEpoch(now, false, false);
  }
}

void StarSimulatorSim::scheduleLampFailure(Nanos at) {
  pendingLampFailures_.insert(std::upper_bound(pendingLampFailures_.begin(), pendingLampFailures_.end(), at),
                              at);
}

void StarSimulatorSim::scheduleOverTemperature(Nanos at) {
  pendingOverTemperatures_.insert(
      std::upper_bound(pendingOverTemperatures_.begin(), pendingOverTemperatures_.end(), at), at);
}

bool StarSimulatorSim::darkByScheduledFault(Nanos t) const {
  return (!pendingLampFailures_.empty() && pendingLampFailures_.front() <= t) ||
         (!pendingOverTemperatures_.empty() && pendingOverTemperatures_.front() <= t);
}

// In time order, each at its own instant (never before the last epoch: epochs stay ordered).
void StarSimulatorSim::applyDueFaults(Nanos now) {
  for (;;) {
    const bool lamp = !pendingLampFailures_.empty() && pendingLampFailures_.front() <= now;
    const bool heat = !pendingOverTemperatures_.empty() && pendingOverTemperatures_.front() <= now;
    if (!lamp && !heat) return;
    const bool lampFirst =
        lamp && (!heat || pendingLampFailures_.front() <= pendingOverTemperatures_.front());
    auto& pending = lampFirst ? pendingLampFailures_ : pendingOverTemperatures_;
    const Nanos at = std::max(pending.front(), history_.back().from);
    pending.erase(pending.begin());
    if (lampFirst) {
      injectLampFailure(at);
    } else {
      injectOverTemperature(at);
    }
  }
}

std::optional<AsciiInstrument::Answer> StarSimulatorSim::answer(std::string_view line, Nanos now) {
  auto parsed = sp::parseCommandLine(line);
  if (!parsed) return Answer{refuse(parsed.error()), settings_.replyLatency};
  if (!parsed->has_value()) return std::nullopt;  // an empty line: no reply
  return Answer{execute(**parsed, now), settings_.replyLatency};
}

std::string StarSimulatorSim::execute(const sp::Command& command, Nanos now) {
  using K = sp::CommandKind;
  switch (command.kind) {
    case K::Identify:
      return ascii::formatIdentityReply(
          ascii::Identity{settings_.vendor, settings_.model, settings_.serial, settings_.firmware});
    case K::Reset:
      lampOn_ = false;
      lampFailure_ = false;
      if (overTemperature_ && now >= cooledAt_) overTemperature_ = false;
      magnitudeCenti_ = 400;
      band_ = SpectralBand{};
      clearErrors();
      startEpoch(now, false, false);
      return ascii::formatOkReply();
    case K::ErrorQuery:
      return nextQueuedError();
    case K::SetMagnitude:
      if (command.magnitudeCenti != magnitudeCenti_) {
        magnitudeCenti_ = command.magnitudeCenti;
        startEpoch(now, true, false);
      }
      return ascii::formatOkReply();
    case K::QueryMagnitude:
      return sp::formatMagnitudeReply(magnitudeCenti_);
    case K::SetBand:
      if (command.band != band_) {
        band_ = command.band;
        startEpoch(now, true, false);
      }
      return ascii::formatOkReply();
    case K::QueryBand:
      return sp::formatBandReply(band_);
    case K::SetLamp:
      if (command.on) {
        if (lampFailure_) return refuse(icd::kLampFailure);
        if (overTemperature_) return refuse(icd::kOverTemperature);
        if (!lampOn_) {
          lampOn_ = true;
          startEpoch(now, true, true);
        }
      } else if (lampOn_) {
        lampOn_ = false;
        startEpoch(now, false, false);
      }
      return ascii::formatOkReply();
    case K::QueryLamp:
      return sp::formatLampReply(lampOn_);
    case K::QueryStatus:
      return sp::formatStatusReply(statusAt(now));
  }
  return refuse(ascii::kCommandError);
}

}  // namespace sb::devices::sim
