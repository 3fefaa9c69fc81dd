#pragma once
// Private to the acquisition library: what the procedures share. The checks (the campaign's
// reference uses checkAngle too) record their issue on the reader and say whether it passed.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "../config_reader.h"
#include "acquisition/bench_config.h"
#include "acquisition/procedure.h"
#include "acquisition/procedures/scan_line.h"
#include "analysis/optics.h"

namespace sb::acq::detail {

inline constexpr int kMaxPositions = 100000;

// A commanded angle inside the bench's limits of its axis; `what` completes "puts ..." when the
// angle is derived from the key rather than being its value.
bool checkAngle(TableReader& r, std::string_view key, double deg, devices::Axis which,
                const BenchConfig& bench, const std::string& what = {});

// A step the controller can command: at least and a multiple of its resolution.
bool checkStep(TableReader& r, std::string_view key, double stepDeg);

// The approach detour of the position at `firstDeg` inside the limits of its axis.
void checkApproach(TableReader& r, const ProcedureSettings& settings, double firstDeg, devices::Axis which,
                   const BenchConfig& bench);

// Random and grid positions are approached on both axes: the detour of the rectangle's corner on
// the approach side must stay inside the limits.
void checkRectangleApproach(TableReader& r, const ProcedureSettings& settings,
                            const devices::AxisLimits& outer, const devices::AxisLimits& inner,
                            const BenchConfig& bench);

// A rectangle side "<axis>_min_deg" .. "<axis>_max_deg", required, inside the bench's limits.
void readSpan(TableReader& r, const char* axisName, devices::Axis which, devices::AxisLimits& out,
              const BenchConfig& bench, bool allowEqual);

devices::Axis otherAxis(devices::Axis axis);

// What reading a scan line's keys (axis, start_deg, step_deg, count) leaves its procedure to check.
struct ScanLineRead {
  double spanDeg = 0.0;                             // first to last position
  const char* extentKey = "";                       // the key to blame for a last position outside the limits
  std::optional<analysis::BenchGeometry> geometry;  // absent when the bench cannot say
};
ScanLineRead readScanLine(TableReader& r, ScanLine& scan, bool axisRequired, const BenchConfig& bench);

// An S-curve needs at least one pixel of travel (its period); a shorter scan would be measured in
// full and only refused by the analysis at the end. Skipped for `analyse = false`.
void checkScanSpan(TableReader& r, const ProcedureSettings& settings, const ScanLine& scan,
                   const ScanLineRead& read, double firstDeg, double otherDeg, const std::string& where);

// One S-curve sequence: `scan.count` positions from (outerBase, innerBase) along the scanned axis,
// each approached along it from the procedure's side. `parameters` gets the scan's own.
void addScanSequence(PlanBuilder& plan, const ProcedureSettings& settings, const ScanLine& scan,
                     std::string name, double outerBase, double innerBase, nlohmann::json parameters);

}  // namespace sb::acq::detail
