#pragma once
// What every procedure of a campaign has, whatever its kind: its name, samples per position, the
// side its positions are approached from, whether it is analysed, and the plain tag of the
// analysis its sequences get. The kinds themselves are listed in procedures.h; how to add one:
// docs/extending.md.

#include <array>
#include <string>
#include <string_view>

#include "analysis/enum_names.h"
#include "analysis/session_analysis.h"

namespace sb::acq {

// From which side every position is reached, so that backlash and servo settling look the same
// at every position. Direct: straight from wherever the turntable is.
enum class Approach { Direct, Positive, Negative };
inline constexpr auto kApproachNames = std::to_array<EnumName<Approach>>(
    {{Approach::Direct, "direct"}, {Approach::Positive, "positive"}, {Approach::Negative, "negative"}});
static_assert(listsEveryEnumerator(kApproachNames));
std::string_view toString(Approach approach);

// The per-session analysis a procedure's sequences get, named by a plain tag so that the analysis
// never sees acquisition's types. One set of tags: the analysis' own (analysis_kind in
// analysis/session_analysis.h: kSCurve, kRandomError, kGrid, kNone), named here as acquisition
// always named them. The tag is also the kind of the stored analysis result.
namespace analysis_tag = ::sb::analysis::analysis_kind;

// The keys every [[procedure]] table has, read before the kind's own.
struct ProcedureSettings {
  std::string name;  // defaults to "<kind>-<number>"
  int samples = 20;
  Approach approach = Approach::Direct;
  double overshootDeg = 0.0;  // approach from target -/+ this (Positive / Negative)
  // false: measured and stored but not analysed at the end of the run (`analyse = false`), which
  // also lets an S-curve scan shorter than one pixel through validation.
  bool analyse = true;
  int line = 0;  // where its [[procedure]] header is, for messages after parsing
};

// Spelled out here so the procedures' headers need neither the TOML reader nor the plan's builder.
namespace detail {
class TableReader;
}
class PlanBuilder;
struct BenchConfig;

}  // namespace sb::acq
