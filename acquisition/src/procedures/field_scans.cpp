#include "acquisition/procedures/field_scans.h"

#include <fmt/format.h>

#include <cmath>

#include "../plan_builder.h"
#include "procedure_common.h"

namespace sb::acq {

using detail::formatNumber;

void FieldScans::read(detail::TableReader& r, const ProcedureSettings& settings, const BenchConfig& bench) {
  const auto line = detail::readScanLine(r, *this, false, bench);
  if (const auto* list = r.array("field_outer_deg")) {
    if (list->empty()) r.bad("field_outer_deg", "must list at least one outer-frame angle");
    for (std::size_t i = 0; i < list->size(); ++i) {
      const toml::node& n = *list->get(i);
      const auto v = n.value<double>();
      if (!v || !(n.is_integer() || n.is_floating_point()) || !std::isfinite(*v)) {
        r.bad("field_outer_deg", fmt::format("must hold numbers only (element {} is not)", i + 1));
        fieldOuterDeg.clear();
        break;
      }
      fieldOuterDeg.push_back(*v);
    }
  } else if (!r.has("field_outer_deg")) {
    r.missing("field_outer_deg", "the outer-frame angles of the field points, e.g. [0, 0.5, 2, 4, 6, 8]");
  }
  r.read("field_inner_deg", fieldInnerDeg, detail::Range{-360.0, 360.0}, "deg");
  detail::checkAngle(r, "field_inner_deg", fieldInnerDeg, devices::Axis::Inner, bench);
  // Each field point (outer, inner); the scanned axis starts at the point + start_deg.
  for (std::size_t i = 0; i < fieldOuterDeg.size(); ++i) {
    const double fieldOuter = fieldOuterDeg[i];
    const std::string point = fmt::format("field point {} ({} deg)", i + 1, formatNumber(fieldOuter));
    if (!detail::checkAngle(r, "field_outer_deg", fieldOuter, devices::Axis::Outer, bench, point)) continue;
    const double base = axis == devices::Axis::Outer ? fieldOuter : fieldInnerDeg;
    const double first = base + startDeg;
    const double last = first + line.spanDeg;
    detail::checkAngle(r, "start_deg", first, axis, bench, "the first position of " + point);
    detail::checkAngle(r, line.extentKey, last, axis, bench, "the last position of " + point);
    detail::checkApproach(r, settings, settings.approach == Approach::Negative ? last : first, axis, bench);
    const double otherDeg = axis == devices::Axis::Outer ? fieldInnerDeg : fieldOuter;
    detail::checkScanSpan(r, settings, *this, line, first, otherDeg, " at " + point);
  }
}

void FieldScans::expand(const ProcedureSettings& settings, PlanBuilder& plan) const {
  for (std::size_t f = 0; f < fieldOuterDeg.size(); ++f) {
    double outerBase = fieldOuterDeg[f];
    double innerBase = fieldInnerDeg;
    (axis == devices::Axis::Outer ? outerBase : innerBase) += startDeg;
    nlohmann::json parameters = plan.commonParameters();
    parameters["field_index"] = f;
    parameters["field_outer_deg"] = fieldOuterDeg[f];
    parameters["field_inner_deg"] = fieldInnerDeg;
    parameters["start_offset_deg"] = startDeg;
    detail::addScanSequence(plan, settings, *this,
                            fmt::format("{}@{}deg", settings.name, formatNumber(fieldOuterDeg[f])), outerBase,
                            innerBase, std::move(parameters));
  }
}

std::string FieldScans::describe() const {
  std::string fields;
  for (const double f : fieldOuterDeg) fields += (fields.empty() ? "" : ", ") + formatNumber(f);
  return fmt::format(
      "{} scans of {} from the field point + {} deg by {} deg x {} positions, field points "
      "outer = [{}] deg, inner {} deg",
      fieldOuterDeg.size(), devices::axisName(axis), formatNumber(startDeg), formatNumber(stepDeg), count,
      fields, formatNumber(fieldInnerDeg));
}

}  // namespace sb::acq
