#pragma once
// Private to the acquisition library: what a procedure's expand() writes the plan with. The
// builder numbers positions, interleaves the campaign's reference revisits and snaps every angle
// to the controller's resolution, so a procedure only says which points it visits, in what order.

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "acquisition/plan.h"

namespace sb::acq {

// The angle on the controller's resolution grid (kTurntableResolutionDeg), never -0.
double snapToResolution(double deg);

// Where an approach detour goes relative to the target: -overshoot from below (Positive),
// +overshoot from above (Negative), nothing for Direct.
double approachOffset(Approach approach, double overshootDeg);

// Both axes' approach points of a rectangle procedure's position (absent for Direct).
std::pair<std::optional<double>, std::optional<double>> rectangleApproach(const ProcedureSettings& settings,
                                                                          double outerDeg, double innerDeg);

class PlanBuilder {
 public:
  explicit PlanBuilder(const CampaignConfig& campaign) : campaign_(campaign) {}
  // Each sequence, numbered, is handed to `done` once complete and dropped from the plan (which
  // then ends empty): the expansion holds one sequence's positions at a time.
  PlanBuilder(const CampaignConfig& campaign, std::function<void(const PlannedSequence&)> done)
      : campaign_(campaign), done_(std::move(done)) {}

  // The procedure whose sequences follow (its index in the campaign, kind and analysis tag).
  void startProcedure(int index, const ProcedureSettings& settings, std::string_view kind,
                      std::string_view analysis);
  // The parameters every procedure stores with its sequences (type, name, samples, approach).
  nlohmann::json commonParameters() const;
  // A new sequence of the current procedure; the measurements after it belong to it.
  void beginSequence(std::string name, std::optional<devices::Axis> scannedAxis,
                     const nlohmann::json& parameters);
  void addMeasurement(int pointIndex, double outerDeg, double innerDeg, std::optional<double> approachOuter,
                      std::optional<double> approachInner, int samples);

  Plan finish();

 private:
  void addReference();
  void push(PlannedPosition p);
  void handOffCurrentSequence();

  const CampaignConfig& campaign_;
  Plan plan_;
  int procedureIndex_ = 0;
  const ProcedureSettings* settings_ = nullptr;
  std::string kind_;
  std::string analysis_;
  int measurements_ = 0;
  int references_ = 0;
  std::function<void(const PlannedSequence&)> done_;
  int sequencesHandedOff_ = 0;
};

}  // namespace sb::acq
