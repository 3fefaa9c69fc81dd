#include "acquisition/progress.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <ostream>

namespace sb::acq {

std::string_view toString(PositionRole role) {
  return role == PositionRole::Reference ? "reference" : "measurement";
}

namespace {

// Rounded so that a line stays short and two runs on simulated time print the same text.
// Divided by the power of ten, not multiplied by its inverse: the result is then the double
// nearest the decimal, which the JSON writer prints as that decimal ("0.3333", not
// "0.33330000000000004").
double roundTo(double value, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(value * scale) / scale;
}

void addProgress(nlohmann::json& j, const ProgressSnapshot& p) {
  j["positions_done"] = p.positionsDone;
  j["positions_total"] = p.positionsTotal;
  j["samples_done"] = p.samplesDone;
  j["samples_total"] = p.samplesTotal;
  j["frames_rejected"] = p.framesRejected;
  j["frames_discarded_early"] = p.framesDiscardedEarly;
  j["faults"] = p.faults;
  j["fraction"] = roundTo(p.fraction(), 4);
  j["elapsed_s"] = roundTo(p.elapsed.count(), 3);
  j["positions_per_min"] = roundTo(p.positionsPerMinute, 3);
  j["eta_s"] = roundTo(p.eta.count(), 3);
}

}  // namespace

std::string toJsonLine(const SessionStarted& e) {
  nlohmann::json j;
  j["event"] = "session_started";
  j["session"] = e.session;
  j["campaign"] = e.campaign;
  j["resumed"] = e.resumed;
  j["positions_already_done"] = e.positionsAlreadyDone;
  j["estimated_s"] = roundTo(e.estimated.count(), 3);
  addProgress(j, e.progress);
  return j.dump();
}

std::string toJsonLine(const SequenceStarted& e) {
  nlohmann::json j;
  j["event"] = "sequence_started";
  j["sequence"] = e.sequence;
  j["name"] = e.name;
  j["positions"] = e.positions;
  j["positions_already_done"] = e.positionsAlreadyDone;
  addProgress(j, e.progress);
  return j.dump();
}

std::string toJsonLine(const PositionDone& e) {
  nlohmann::json j;
  j["event"] = "position_done";
  j["sequence"] = e.sequence;
  j["position"] = e.position;
  j["role"] = std::string(toString(e.role));
  j["outer_deg"] = e.outerDeg;
  j["inner_deg"] = e.innerDeg;
  j["samples"] = e.samples;
  j["rejected"] = e.rejected;
  j["discarded_early"] = e.discardedEarly;
  j["attempts"] = e.attempts;
  j["settle_s"] = roundTo(e.settle.count(), 6);
  if (const auto& d = e.settleDecision) {
    j["settle_outcome"] = std::string(db::toString(d->outcome));
    j["settle_frames"] = d->framesLookedAt;
    j["settle_waited_s"] = roundTo(static_cast<double>(d->waitedNs) * 1e-9, 6);
    j["settle_score"] = d->statistic ? nlohmann::json(roundTo(*d->statistic, 4)) : nlohmann::json();
  }
  addProgress(j, e.progress);
  return j.dump();
}

std::string toJsonLine(const FaultReported& e) {
  nlohmann::json j;
  j["event"] = "fault";
  j["sequence"] = e.sequence < 0 ? nlohmann::json() : nlohmann::json(e.sequence);
  j["position"] = e.position < 0 ? nlohmann::json() : nlohmann::json(e.position);
  j["kind"] = e.kind;
  j["device"] = e.device;
  j["message"] = e.message;
  j["action"] = std::string(db::toString(e.action));
  addProgress(j, e.progress);
  return j.dump();
}

std::string toJsonLine(const SessionFinished& e) {
  nlohmann::json j;
  j["event"] = "session_finished";
  j["session"] = e.session;
  j["status"] = std::string(db::toString(e.status));
  j["reason"] = e.reason;
  addProgress(j, e.progress);
  return j.dump();
}

void JsonLinesProgress::sessionStarted(const SessionStarted& e) {
  out_ << toJsonLine(e) << '\n' << std::flush;
}
void JsonLinesProgress::sequenceStarted(const SequenceStarted& e) {
  out_ << toJsonLine(e) << '\n' << std::flush;
}
void JsonLinesProgress::positionDone(const PositionDone& e) {
  out_ << toJsonLine(e) << '\n' << std::flush;
}
void JsonLinesProgress::fault(const FaultReported& e) {
  out_ << toJsonLine(e) << '\n' << std::flush;
}
void JsonLinesProgress::sessionFinished(const SessionFinished& e) {
  out_ << toJsonLine(e) << '\n' << std::flush;
}

ProgressTracker::ProgressTracker(int positionsTotal, long long samplesTotal, Seconds estimatedTotal)
    : positionsTotal_(std::max(positionsTotal, 0)), samplesTotal_(std::max(samplesTotal, 0LL)) {
  if (positionsTotal_ > 0 && estimatedTotal.count() > 0.0) {
    estimatedPerPosition_ = estimatedTotal / positionsTotal_;
  }
}

void ProgressTracker::start(Seconds now, int positionsAlreadyDone, long long samplesAlreadyDone) {
  startedAt_ = now;
  alreadyDone_ = std::clamp(positionsAlreadyDone, 0, positionsTotal_);
  samplesDone_ = std::max(samplesAlreadyDone, 0LL);
  doneThisRun_ = 0;
  rejected_ = 0;
  discardedEarly_ = 0;
  faults_ = 0;
}

void ProgressTracker::positionDone(int samples, int rejected, int discardedEarly) {
  ++doneThisRun_;
  samplesDone_ += samples;
  rejected_ += rejected;
  discardedEarly_ += discardedEarly;
}

ProgressSnapshot ProgressTracker::snapshot(Seconds now) const {
  // The pace needs a few positions before it says more than the plan's model does.
  constexpr int kPositionsForFullWeight = 5;
  ProgressSnapshot s;
  s.positionsTotal = positionsTotal_;
  s.positionsDone = std::min(alreadyDone_ + doneThisRun_, positionsTotal_);
  s.samplesTotal = samplesTotal_;
  s.samplesDone = samplesDone_;
  s.framesRejected = rejected_;
  s.framesDiscardedEarly = discardedEarly_;
  s.faults = faults_;
  s.elapsed = std::max(now - startedAt_, Seconds{0});
  const double elapsedS = s.elapsed.count();
  if (doneThisRun_ > 0 && elapsedS > 0.0) s.positionsPerMinute = 60.0 * doneThisRun_ / elapsedS;
  const int left = positionsTotal_ - s.positionsDone;
  double perPositionS = estimatedPerPosition_.count();
  if (doneThisRun_ > 0 && elapsedS > 0.0) {
    const double observedS = elapsedS / doneThisRun_;
    const double w = std::min(1.0, static_cast<double>(doneThisRun_) / kPositionsForFullWeight);
    perPositionS = perPositionS > 0.0 ? (1.0 - w) * perPositionS + w * observedS : observedS;
  }
  s.eta = Seconds{std::max(0.0, perPositionS * left)};
  return s;
}

}  // namespace sb::acq
