#pragma once
// The list of procedure kinds a campaign file may name (`[[procedure]] type = "..."`). Each kind is
// one type with its own file pair (acquisition/procedures/, acquisition/src/procedures/): its keys
// and their checks, its expansion into sequences and positions, its --dry-run description and the
// tag of its analysis. Adding a kind is its file pair and one entry in ProcedureSpec below
// (docs/extending.md).

#include <optional>
#include <string_view>
#include <variant>
#include <vector>

#include "acquisition/procedure.h"
#include "acquisition/procedures/calibration_grid.h"
#include "acquisition/procedures/cross_scans.h"
#include "acquisition/procedures/field_scans.h"
#include "acquisition/procedures/random_positions.h"
#include "acquisition/procedures/scurve_scan.h"

namespace sb::acq {

// The order is the one the campaign file's messages list the kinds in.
using ProcedureSpec = std::variant<SCurveScan, FieldScans, CrossScans, RandomPositions, CalibrationGrid>;

struct Procedure : ProcedureSettings {
  ProcedureSpec spec;

  std::string_view kind() const;  // the campaign file's type string
  std::string_view analysis()
      const;  // the analysis tag of its sequences (analysis_tag::kNone if not analysed)
};

// The kind strings, in the list's order.
std::vector<std::string_view> procedureKinds();
// A default procedure of the kind a campaign file names; nullopt for a name not in the list.
std::optional<ProcedureSpec> procedureOfKind(std::string_view kind);

}  // namespace sb::acq
