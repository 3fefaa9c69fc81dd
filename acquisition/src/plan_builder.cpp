#include "plan_builder.h"

#include <cmath>

#include "devices/turntable_icd.h"

namespace sb::acq {

// Commanded angles sit on the controller's resolution grid, so the plan says exactly what the
// controller will be told (and repeated expansions compare equal).
// Dividing the whole count by 1e5 (not multiplying by 1e-5) gives the double nearest the decimal
// angle, so -6 stays -6 and 90 stays 90 (a product would land one ulp off and outside a limit).
double snapToResolution(double deg) {
  constexpr double kStepsPerDeg = devices::turntable_icd::kStepsPerDeg;
  const double snapped = std::round(deg * kStepsPerDeg) / kStepsPerDeg;
  return snapped == 0.0 ? 0.0 : snapped;  // no -0
}

double approachOffset(Approach approach, double overshootDeg) {
  switch (approach) {
    case Approach::Positive:
      return -overshootDeg;
    case Approach::Negative:
      return overshootDeg;
    case Approach::Direct:
      return 0.0;
  }
  return 0.0;
}

std::pair<std::optional<double>, std::optional<double>> rectangleApproach(const ProcedureSettings& settings,
                                                                          double outerDeg, double innerDeg) {
  if (settings.approach == Approach::Direct) return {std::nullopt, std::nullopt};
  const double offset = approachOffset(settings.approach, settings.overshootDeg);
  return {outerDeg + offset, innerDeg + offset};
}

void PlanBuilder::startProcedure(int index, const ProcedureSettings& settings, std::string_view kind,
                                 std::string_view analysis) {
  procedureIndex_ = index;
  settings_ = &settings;
  kind_ = std::string(kind);
  analysis_ = std::string(analysis);
}

nlohmann::json PlanBuilder::commonParameters() const {
  nlohmann::json j;
  j["type"] = kind_;
  j["name"] = settings_->name;
  j["samples"] = settings_->samples;
  j["approach"] = std::string(toString(settings_->approach));
  j["overshoot_deg"] = settings_->overshootDeg;
  return j;
}

void PlanBuilder::beginSequence(std::string name, std::optional<devices::Axis> scannedAxis,
                                const nlohmann::json& parameters) {
  handOffCurrentSequence();
  PlannedSequence seq;
  seq.procedureIndex = procedureIndex_;
  seq.name = std::move(name);
  seq.kind = kind_;
  seq.analysis = analysis_;
  seq.scannedAxis = scannedAxis;
  seq.parametersJson = parameters.dump();
  plan_.sequences.push_back(std::move(seq));
}

void PlanBuilder::addMeasurement(int pointIndex, double outerDeg, double innerDeg,
                                 std::optional<double> approachOuter, std::optional<double> approachInner,
                                 int samples) {
  if (campaign_.reference && measurements_ % campaign_.reference->everyPositions == 0) addReference();
  PlannedPosition p;
  p.role = PositionRole::Measurement;
  p.pointIndex = pointIndex;
  p.outerDeg = snapToResolution(outerDeg);
  p.innerDeg = snapToResolution(innerDeg);
  if (approachOuter) p.approachOuterDeg = snapToResolution(*approachOuter);
  if (approachInner) p.approachInnerDeg = snapToResolution(*approachInner);
  p.samples = samples;
  push(std::move(p));
  ++measurements_;
}

Plan PlanBuilder::finish() {
  if (campaign_.reference && !plan_.sequences.empty() && measurements_ > 0) addReference();
  handOffCurrentSequence();
  plan_.campaign = campaign_;
  return std::move(plan_);
}

void PlanBuilder::handOffCurrentSequence() {
  if (!done_ || plan_.sequences.empty()) return;
  PlannedSequence& seq = plan_.sequences.back();
  seq.index = sequencesHandedOff_++;
  done_(seq);
  plan_.sequences.clear();
}

void PlanBuilder::addReference() {
  const ReferencePosition& ref = *campaign_.reference;
  PlannedPosition p;
  p.role = PositionRole::Reference;
  p.pointIndex = references_++;
  p.outerDeg = snapToResolution(ref.outerDeg);
  p.innerDeg = snapToResolution(ref.innerDeg);
  p.approachOuterDeg = snapToResolution(ref.outerDeg - kReferenceOvershootDeg);
  p.approachInnerDeg = snapToResolution(ref.innerDeg - kReferenceOvershootDeg);
  p.samples = ref.samples;
  push(std::move(p));
}

void PlanBuilder::push(PlannedPosition p) {
  auto& positions = plan_.sequences.back().positions;
  p.ordinal = static_cast<int>(positions.size());
  positions.push_back(std::move(p));
}

}  // namespace sb::acq
