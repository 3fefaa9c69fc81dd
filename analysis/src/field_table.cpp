#include "analysis/field_table.h"

#include <cmath>
#include <string>

#include "analysis/compensation.h"

namespace sb::analysis {

namespace {

const char* axisName(ScanAxis a) {
  return a == ScanAxis::Outer ? "x" : "y";
}

bool startsAtCentre(const ScanRecord& s) {
  constexpr double kAtZeroDeg = 1e-9;
  return !s.positions.empty() && std::abs(s.positions.front().commandedDeg) < kAtZeroDeg &&
         std::abs(s.positions.front().otherDeg) < kAtZeroDeg;
}

}  // namespace

NotComputed noCentreModel(ScanAxis axis, const std::string* centreScan) {
  return {std::string("field table centre-model columns along ") + axisName(axis),
          centreScan ? "the centre scan " + *centreScan + " could not be fitted"
                     : "no scan along this axis starts at outer = inner = 0 and no centre model was given"};
}

Result<FieldTableScan> analyseFieldTableScan(const ScanRecord& s, const BenchGeometry& geometry,
                                             int harmonics) {
  auto e = extractScurveOptics(s.positions, s.axis, geometry);
  if (!e) return tl::unexpected(e.error());
  if (!e->usable) return fail(Errc::NotUsable, e->reason);
  auto fit = fitScurve(*e, ScurveFitOptions{harmonics, false});
  if (!fit) return tl::unexpected(fit.error());
  if (!fit->usable) return fail(Errc::NotUsable, fit->reason);
  return FieldTableScan{std::move(*e), fit->model()};
}

std::optional<FieldTableRow> fieldTableRow(const ScanRecord& s, const FieldTableScan& a,
                                           const std::optional<HarmonicModel>& centreModel, bool centre,
                                           const BenchGeometry& geometry,
                                           std::vector<NotComputed>& notComputed) {
  const ScanAxis axis = s.axis;
  FieldTableRow row;
  row.name = s.name;
  row.procedure = s.procedure;
  row.axis = axis;
  row.centre = centre;
  const ScanPosition& first = s.positions.front();
  row.outerDeg = axis == ScanAxis::Outer ? first.commandedDeg : first.otherDeg;
  row.innerDeg = axis == ScanAxis::Outer ? first.otherDeg : first.commandedDeg;
  const ScanPosition& mid = s.positions[s.positions.size() / 2];
  const double midOuter = axis == ScanAxis::Outer ? mid.commandedDeg : mid.otherDeg;
  const double midInner = axis == ScanAxis::Outer ? mid.otherDeg : mid.commandedDeg;
  if (auto p = geometry.imagePoint(midOuter, midInner))
    if (auto f = geometry.fieldAngleDeg(p->xPx, p->yPx)) row.fieldAngleDeg = *f;
  row.stdBeforePx = a.extraction.errorStdPx;
  auto own = compensateScurve(a.extraction, a.model);
  if (!own) {
    notComputed.push_back({"field table row " + s.name, own.error().message});
    return std::nullopt;
  }
  row.stdAfterOwnModelPx = own->stdAfterPx;
  row.improvementOwnModelPct = own->improvementPercent;
  if (centreModel) {
    auto c = compensateScurve(a.extraction, *centreModel);
    if (c) {
      row.stdAfterCentreModelPx = c->stdAfterPx;
      row.improvementCentreModelPct = c->improvementPercent;
    } else {
      notComputed.push_back({"field table centre-model columns of " + s.name, c.error().message});
    }
  }
  return row;
}

Result<FieldTable> fieldTable(std::span<const ScanRecord> scans, const BenchGeometry& geometry,
                              const FieldTableOptions& options) {
  if (options.harmonics < 0 || options.harmonics > kMaxHarmonics)
    return fail(Errc::InvalidArgument, "fieldTable: harmonics " + std::to_string(options.harmonics) +
                                           " outside 0 .. " + std::to_string(kMaxHarmonics));
  FieldTable out;
  for (ScanAxis axis : {ScanAxis::Outer, ScanAxis::Inner}) {
    const std::optional<HarmonicModel>& given =
        axis == ScanAxis::Outer ? options.centreModelX : options.centreModelY;
    if (given) {
      // The given model must itself be invertible; compensate() checks it once here.
      if (auto c = compensate(*given, 0.0); !c)
        return fail(Errc::InvalidArgument, std::string("fieldTable: centre model along ") + axisName(axis) +
                                               ": " + c.error().message);
    }
    std::vector<std::size_t> order;
    std::optional<std::size_t> centreIndex;
    for (std::size_t i = 0; i < scans.size(); ++i) {
      if (scans[i].axis != axis) continue;
      if (!centreIndex && startsAtCentre(scans[i]))
        centreIndex = i;
      else
        order.push_back(i);
    }
    if (centreIndex) order.insert(order.begin(), *centreIndex);
    if (order.empty()) continue;

    std::optional<HarmonicModel> centreModel = given;
    std::vector<std::optional<FieldTableScan>> analysed(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) {
      const ScanRecord& s = scans[order[k]];
      auto a = analyseFieldTableScan(s, geometry, options.harmonics);
      if (!a) {
        out.notComputed.push_back({"field table row " + s.name, a.error().message});
        continue;
      }
      analysed[k] = std::move(*a);
      if (!centreModel && centreIndex && order[k] == *centreIndex) centreModel = analysed[k]->model;
    }
    if (!centreModel)
      out.notComputed.push_back(noCentreModel(axis, centreIndex ? &scans[*centreIndex].name : nullptr));

    for (std::size_t k = 0; k < order.size(); ++k) {
      if (!analysed[k]) continue;
      const bool centre = centreIndex && order[k] == *centreIndex && !given;
      if (auto row =
              fieldTableRow(scans[order[k]], *analysed[k], centreModel, centre, geometry, out.notComputed))
        out.rows.push_back(std::move(*row));
    }
  }
  return out;
}

}  // namespace sb::analysis
