#include "acquisition/campaign_config.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "config_reader.h"

namespace sb::acq {

using detail::formatNumber;
using detail::Range;
using detail::TableReader;

std::string_view toString(ProcedureType type) {
  switch (type) {
    case ProcedureType::SCurve:
      return "scurve";
    case ProcedureType::SCurveField:
      return "scurve_field";
    case ProcedureType::RandomPositions:
      return "random_positions";
    case ProcedureType::Grid:
      return "grid";
  }
  return "?";
}

std::string_view toString(Approach approach) {
  switch (approach) {
    case Approach::Direct:
      return "direct";
    case Approach::Positive:
      return "positive";
    case Approach::Negative:
      return "negative";
  }
  return "?";
}

std::string_view toString(FinalLamp lamp) {
  switch (lamp) {
    case FinalLamp::Off:
      return "off";
    case FinalLamp::On:
      return "on";
    case FinalLamp::Unchanged:
      return "unchanged";
  }
  return "?";
}

Result<CampaignConfig> loadCampaignConfig(const std::filesystem::path& path, const BenchConfig& bench) {
  auto text = readTextFile(path);
  if (!text) return tl::unexpected(text.error());
  return parseCampaignConfig(*text, path.string(), bench);
}

namespace {

constexpr int kMaxSamples = 100000;
constexpr int kMaxPositions = 100000;

std::string limitsText(const AxisConfig& axis, devices::Axis which) {
  return fmt::format("the {} axis limits {} .. {} deg", devices::axisName(which),
                     formatNumber(axis.limits.minDeg), formatNumber(axis.limits.maxDeg));
}

// Checks the bench's rules for a commanded angle; `what` completes "puts ..." when the angle is
// derived from the key rather than being its value.
bool checkAngle(TableReader& r, std::string_view key, double deg, devices::Axis which,
                const BenchConfig& bench, const std::string& what = {}) {
  const AxisConfig& axis = bench.turntable.axis(which);
  if (axis.limits.contains(deg)) return true;
  if (what.empty())
    r.bad(key, "is outside " + limitsText(axis, which));
  else
    r.bad(key, "puts " + what + " at " + formatNumber(deg) + " deg, outside " + limitsText(axis, which));
  return false;
}

// A step the controller can command: at least and a multiple of its resolution.
bool checkStep(TableReader& r, std::string_view key, double stepDeg) {
  if (stepDeg <= 0.0) {
    r.bad(key, "must be > 0 deg");
    return false;
  }
  if (stepDeg < kTurntableResolutionDeg * (1.0 - 1e-9)) {
    r.bad(key, "is below the turntable resolution " + formatNumber(kTurntableResolutionDeg) + " deg");
    return false;
  }
  const double steps = stepDeg / kTurntableResolutionDeg;
  if (std::fabs(steps - std::round(steps)) > 1e-6) {
    r.bad(key,
          "is not a multiple of the turntable resolution " + formatNumber(kTurntableResolutionDeg) + " deg");
    return false;
  }
  return true;
}

devices::Axis otherAxis(devices::Axis axis) {
  return axis == devices::Axis::Outer ? devices::Axis::Inner : devices::Axis::Outer;
}

void readAxisKey(TableReader& r, std::string_view key, devices::Axis& out) {
  r.choice(key, out, {{"outer", devices::Axis::Outer}, {"inner", devices::Axis::Inner}});
}

// Both angles of the approach detour of a scan's first position, inside the limits.
void checkApproach(TableReader& r, const Procedure& p, double firstDeg, devices::Axis which,
                   const BenchConfig& bench) {
  if (p.approach == Approach::Direct) return;
  const double sign = p.approach == Approach::Positive ? -1.0 : 1.0;
  const char* key = r.has("overshoot_deg") ? "overshoot_deg" : "approach";
  checkAngle(r, key, firstDeg + sign * p.overshootDeg, which, bench, "the approach point");
}

// The image distance (px, along the scanned axis) between a scan's first and last position, as
// the analysis' optics truth will predict it; nullopt when the geometry cannot say.
std::optional<double> scanSpanPx(const analysis::BenchGeometry& geometry, devices::Axis axis, double firstDeg,
                                 double lastDeg, double otherDeg) {
  const bool outer = axis == devices::Axis::Outer;
  const auto a = outer ? geometry.imagePoint(firstDeg, otherDeg) : geometry.imagePoint(otherDeg, firstDeg);
  const auto b = outer ? geometry.imagePoint(lastDeg, otherDeg) : geometry.imagePoint(otherDeg, lastDeg);
  if (!a || !b) return std::nullopt;
  return std::fabs(outer ? b->xPx - a->xPx : b->yPx - a->yPx);
}

// An S-curve needs at least one pixel of travel (its period); a shorter scan would be measured in
// full and only refused by the analysis at the end.
void checkScanSpan(TableReader& r, const Procedure& p, const char* extentKey, double firstDeg,
                   double otherDeg, const std::string& where, const analysis::BenchGeometry& geometry) {
  if (!p.analyse) return;
  const double spanDeg = p.scurve.stepDeg * (p.scurve.count - 1);
  const auto spanPx = scanSpanPx(geometry, p.scurve.axis, firstDeg, firstDeg + spanDeg, otherDeg);
  if (!spanPx || *spanPx >= 1.0) return;
  r.bad(extentKey,
        fmt::format("makes the scan of \"{}\"{} span {:.3f} px ({} deg x {} steps), less than the one "
                    "pixel an S-curve analysis needs: lengthen the scan or set analyse = false",
                    detail::shorten(p.name), where, *spanPx, formatNumber(p.scurve.stepDeg),
                    p.scurve.count - 1));
}

void readSCurve(TableReader& r, Procedure& p, const BenchConfig& bench) {
  auto& s = p.scurve;
  const bool field = p.type == ProcedureType::SCurveField;
  if (r.has("axis"))
    readAxisKey(r, "axis", s.axis);
  else if (!field)
    r.missing("axis", "\"outer\" or \"inner\": the scanned axis");
  r.read("start_deg", s.startDeg, Range{-360.0, 360.0}, "deg");
  if (const auto step = r.number("step_deg")) {
    if (checkStep(r, "step_deg", *step)) s.stepDeg = *step;
  }
  r.read("count", s.count, Range{2.0, kMaxPositions}, "positions");
  const double spanDeg = s.stepDeg * (s.count - 1);
  const auto other = otherAxis(s.axis);
  // The key to blame for a last position outside the limits: the one the user wrote.
  const char* extentKey = r.has("count") ? "count" : r.has("step_deg") ? "step_deg" : "start_deg";

  const auto geometry = benchGeometry(bench);

  if (!field) {
    r.read("hold_deg", s.holdDeg, Range{-360.0, 360.0}, "deg");
    if (checkAngle(r, "start_deg", s.startDeg, s.axis, bench)) {
      checkAngle(r, extentKey, s.startDeg + spanDeg, s.axis, bench,
                 fmt::format("the last position (number {})", s.count));
      checkApproach(r, p, p.approach == Approach::Negative ? s.startDeg + spanDeg : s.startDeg, s.axis,
                    bench);
    }
    if (r.has("hold_deg")) checkAngle(r, "hold_deg", s.holdDeg, other, bench);
    if (geometry) checkScanSpan(r, p, extentKey, s.startDeg, s.holdDeg, "", *geometry);
    return;
  }

  // scurve_field: a field point (outer, inner); the scanned axis starts at the point + start_deg.
  if (const auto* list = r.array("field_outer_deg")) {
    if (list->empty()) r.bad("field_outer_deg", "must list at least one outer-frame angle");
    for (std::size_t i = 0; i < list->size(); ++i) {
      const toml::node& n = *list->get(i);
      const auto v = n.value<double>();
      if (!v || !(n.is_integer() || n.is_floating_point()) || !std::isfinite(*v)) {
        r.bad("field_outer_deg", fmt::format("must hold numbers only (element {} is not)", i + 1));
        s.fieldOuterDeg.clear();
        break;
      }
      s.fieldOuterDeg.push_back(*v);
    }
  } else if (!r.has("field_outer_deg")) {
    r.missing("field_outer_deg", "the outer-frame angles of the field points, e.g. [0, 0.5, 2, 4, 6, 8]");
  }
  r.read("field_inner_deg", s.fieldInnerDeg, Range{-360.0, 360.0}, "deg");
  checkAngle(r, "field_inner_deg", s.fieldInnerDeg, devices::Axis::Inner, bench);
  for (std::size_t i = 0; i < s.fieldOuterDeg.size(); ++i) {
    const double fieldOuter = s.fieldOuterDeg[i];
    const std::string point = fmt::format("field point {} ({} deg)", i + 1, formatNumber(fieldOuter));
    if (!checkAngle(r, "field_outer_deg", fieldOuter, devices::Axis::Outer, bench, point)) continue;
    const double base = s.axis == devices::Axis::Outer ? fieldOuter : s.fieldInnerDeg;
    const double first = base + s.startDeg;
    checkAngle(r, "start_deg", first, s.axis, bench, "the first position of " + point);
    checkAngle(r, extentKey, first + spanDeg, s.axis, bench, "the last position of " + point);
    checkApproach(r, p, p.approach == Approach::Negative ? first + spanDeg : first, s.axis, bench);
    const double otherDeg = s.axis == devices::Axis::Outer ? s.fieldInnerDeg : fieldOuter;
    if (geometry) checkScanSpan(r, p, extentKey, first, otherDeg, " at " + point, *geometry);
  }
}

// Random and grid positions are approached on both axes: the detour of the rectangle's corner on
// the approach side must stay inside the limits.
void checkRectangleApproach(TableReader& r, const Procedure& p, const devices::AxisLimits& outer,
                            const devices::AxisLimits& inner, const BenchConfig& bench) {
  if (p.approach == Approach::Direct) return;
  const bool positive = p.approach == Approach::Positive;
  checkApproach(r, p, positive ? outer.minDeg : outer.maxDeg, devices::Axis::Outer, bench);
  checkApproach(r, p, positive ? inner.minDeg : inner.maxDeg, devices::Axis::Inner, bench);
}

// A rectangle side "<axis>_min_deg" .. "<axis>_max_deg", required, inside the bench's limits.
void readSpan(TableReader& r, const char* axisName, devices::Axis which, devices::AxisLimits& out,
              const BenchConfig& bench, bool allowEqual) {
  const std::string minKey = std::string(axisName) + "_min_deg";
  const std::string maxKey = std::string(axisName) + "_max_deg";
  const auto lo = r.number(minKey);
  const auto hi = r.number(maxKey);
  if (!lo && !r.has(minKey)) r.missing(minKey, "deg");
  if (!hi && !r.has(maxKey)) r.missing(maxKey, "deg");
  if (!lo || !hi) return;
  bool ok = checkAngle(r, minKey, *lo, which, bench);
  ok = checkAngle(r, maxKey, *hi, which, bench) && ok;
  if (allowEqual ? *hi < *lo : *hi <= *lo) {
    r.bad(maxKey,
          std::string("must be ") + (allowEqual ? ">=" : ">") + " " + minKey + " = " + formatNumber(*lo));
    ok = false;
  }
  if (ok) out = devices::AxisLimits{*lo, *hi};
}

void readRandom(TableReader& r, Procedure& p, const BenchConfig& bench) {
  auto& s = p.random;
  r.read("count", s.count, Range{1.0, kMaxPositions}, "positions");
  if (const auto seed = r.integer("seed")) {
    if (*seed < 0)
      r.bad("seed", "must be >= 0");
    else
      s.seed = static_cast<std::uint64_t>(*seed);
  } else if (!r.has("seed")) {
    r.missing("seed", "an integer >= 0, so the positions can be drawn again");
  }
  readSpan(r, "outer", devices::Axis::Outer, s.outer, bench, false);
  readSpan(r, "inner", devices::Axis::Inner, s.inner, bench, false);
  checkRectangleApproach(r, p, s.outer, s.inner, bench);
}

void readGridAxis(TableReader& r, const char* axisName, devices::Axis which, devices::AxisLimits& span,
                  double& stepDeg, const BenchConfig& bench) {
  readSpan(r, axisName, which, span, bench, true);
  const std::string stepKey = std::string(axisName) + "_step_deg";
  if (const auto step = r.number(stepKey)) {
    if (checkStep(r, stepKey, *step))
      stepDeg = *step;
    else
      return;
  }
  const double intervals = (span.maxDeg - span.minDeg) / stepDeg;
  if (std::fabs(intervals - std::round(intervals)) > 1e-6) {
    r.bad(r.has(stepKey) ? stepKey : std::string(axisName) + "_max_deg",
          fmt::format("does not divide the {} range {} .. {} deg into whole steps", axisName,
                      formatNumber(span.minDeg), formatNumber(span.maxDeg)));
  } else if (intervals + 1.0 > kMaxPositions) {
    r.bad(stepKey, "gives more than 100000 grid lines");
  }
}

void readGrid(TableReader& r, Procedure& p, const BenchConfig& bench) {
  readGridAxis(r, "outer", devices::Axis::Outer, p.grid.outer, p.grid.outerStepDeg, bench);
  readGridAxis(r, "inner", devices::Axis::Inner, p.grid.inner, p.grid.innerStepDeg, bench);
  checkRectangleApproach(r, p, p.grid.outer, p.grid.inner, bench);
}

void readProcedure(const toml::table& t, int number, Procedure& p, const CampaignConfig& campaign,
                   const BenchConfig& bench, ConfigIssues& issues, const detail::SourceText& text) {
  TableReader r(t, fmt::format("procedure[{}]", number), issues, text);
  p.line = r.line();
  p.samples = campaign.defaultSamples;
  if (!r.has("type")) {
    // No finish(): the other keys depend on the type, unknown-key reports would mislead.
    r.missing("type", "\"scurve\", \"scurve_field\", \"random_positions\" or \"grid\"");
    return;
  }
  bool typeOk = false;
  if (const auto type = r.string("type")) {
    for (const auto candidate : {ProcedureType::SCurve, ProcedureType::SCurveField,
                                 ProcedureType::RandomPositions, ProcedureType::Grid}) {
      if (*type == toString(candidate)) {
        p.type = candidate;
        typeOk = true;
      }
    }
    if (!typeOk) r.bad("type", "is not one of \"scurve\", \"scurve_field\", \"random_positions\", \"grid\"");
  }
  if (!typeOk) return;

  p.name = fmt::format("{}-{}", toString(p.type), number);
  if (const auto name = r.string("name")) {
    if (name->empty())
      r.bad("name", "must not be empty");
    else
      p.name = *name;
  }
  r.read("samples", p.samples, Range{1.0, kMaxSamples}, "");
  if (p.samples > campaign.validation.maxFramesPerPosition) {
    r.bad(r.has("samples") ? "samples" : "type",
          fmt::format("needs {} samples per position but sampling.max_frames_per_position is {}", p.samples,
                      campaign.validation.maxFramesPerPosition));
  }
  const bool scan = p.type == ProcedureType::SCurve || p.type == ProcedureType::SCurveField;
  // S-curves are measured from one side by default (the paper's relative increments assume it);
  // the other procedures go straight.
  p.approach = scan ? Approach::Positive : Approach::Direct;
  p.overshootDeg = scan ? 0.01 : 0.0;
  r.choice(
      "approach", p.approach,
      {{"direct", Approach::Direct}, {"positive", Approach::Positive}, {"negative", Approach::Negative}});
  if (p.approach == Approach::Direct) {
    if (r.has("overshoot_deg")) r.bad("overshoot_deg", "needs approach = \"positive\" or \"negative\"");
    p.overshootDeg = 0.0;
  } else {
    if (!scan && !r.has("overshoot_deg")) p.overshootDeg = 0.01;
    if (const auto o = r.number("overshoot_deg")) {
      if (*o < kTurntableResolutionDeg || *o > 10.0) {
        r.bad("overshoot_deg", "is outside 0.00001 .. 10 deg (an approach needs an overshoot)");
      } else {
        p.overshootDeg = *o;
      }
    }
  }

  r.read("analyse", p.analyse);

  switch (p.type) {
    case ProcedureType::SCurve:
    case ProcedureType::SCurveField:
      readSCurve(r, p, bench);
      break;
    case ProcedureType::RandomPositions:
      readRandom(r, p, bench);
      break;
    case ProcedureType::Grid:
      readGrid(r, p, bench);
      break;
  }
  r.finish();
}

}  // namespace

Result<CampaignConfig> parseCampaignConfig(std::string_view text, std::string_view fileName,
                                           const BenchConfig& bench) {
  ConfigIssues issues{std::string(fileName)};
  const auto root = detail::parseToml(text, issues);
  if (!root) return tl::unexpected(issues.toError());
  const detail::SourceText source(text);

  CampaignConfig cfg;
  TableReader r(*root, "", issues, source);

  if (const auto* t = r.table("campaign")) {
    TableReader c(*t, "campaign", issues, source);
    if (const auto name = c.string("name")) {
      if (name->empty())
        c.bad("name", "must not be empty");
      else
        cfg.name = *name;
    } else if (!c.has("name")) {
      c.missing("name", "a string naming the campaign");
    }
    c.read("operator", cfg.operatorName);
    c.read("notes", cfg.notes);
    c.finish();
  } else if (!r.has("campaign")) {
    r.missing("campaign", "a [campaign] table with at least name");
  }

  if (const auto* t = r.table("star")) {
    TableReader s(*t, "star", issues, source);
    s.read("magnitude", cfg.starMagnitude, Range{-1.0, 8.0}, "mv");
    if (const auto* band = s.array("band_nm")) {
      const bool whole = band->size() == 2 && (*band)[0].is_integer() && (*band)[1].is_integer();
      const std::int64_t lo = whole ? (*band)[0].as_integer()->get() : 0;
      const std::int64_t hi = whole ? (*band)[1].as_integer()->get() : 0;
      if (!whole) {
        s.bad("band_nm", "must be two whole numbers [lo_nm, hi_nm]");
      } else if (lo < 400 || hi > 1000 || lo >= hi) {
        s.bad("band_nm", "must lie inside 400 .. 1000 nm with lo < hi");
      } else {
        cfg.band = devices::SpectralBand{static_cast<int>(lo), static_cast<int>(hi)};
      }
    }
    s.finish();
  }

  if (const auto* t = r.table("settling")) {
    TableReader s(*t, "settling", issues, source);
    s.readMs("extra_settle_ms", cfg.settling.extraSettle, Range{0.0, 600000.0});
    s.read("wait_star_stable", cfg.settling.waitStarStable);
    s.readMs("star_stable_timeout_ms", cfg.settling.starStableTimeout, Range{1.0, 600000.0});
    s.read("discard_early_exposures", cfg.settling.discardEarlyExposures);
    s.finish();
  }

  if (const auto* t = r.table("sampling")) {
    TableReader s(*t, "sampling", issues, source);
    s.read("samples", cfg.defaultSamples, Range{1.0, kMaxSamples}, "");
    s.read("require_single_star", cfg.validation.requireSingleStar);
    s.read("reject_saturated", cfg.validation.rejectSaturated);
    s.read("reject_flagged", cfg.validation.rejectFlagged);
    s.read("max_frames_per_position", cfg.validation.maxFramesPerPosition, Range{1.0, 1e7}, "frames");
    s.read("max_attempts_per_position", cfg.validation.maxAttemptsPerPosition, Range{1.0, 100.0}, "");
    if (cfg.defaultSamples > cfg.validation.maxFramesPerPosition) {
      s.bad(s.has("samples") ? "samples" : "max_frames_per_position",
            "asks for more samples than max_frames_per_position allows frames");
    }
    s.finish();
  }

  if (const auto* t = r.table("reference")) {
    TableReader s(*t, "reference", issues, source);
    ReferencePosition ref;
    ref.samples = cfg.defaultSamples;
    s.read("outer_deg", ref.outerDeg, Range{-360.0, 360.0}, "deg");
    s.read("inner_deg", ref.innerDeg, Range{-360.0, 360.0}, "deg");
    checkAngle(s, "outer_deg", ref.outerDeg, devices::Axis::Outer, bench);
    checkAngle(s, "inner_deg", ref.innerDeg, devices::Axis::Inner, bench);
    checkAngle(s, "outer_deg", ref.outerDeg - kReferenceOvershootDeg, devices::Axis::Outer, bench,
               "the reference's approach point");
    checkAngle(s, "inner_deg", ref.innerDeg - kReferenceOvershootDeg, devices::Axis::Inner, bench,
               "the reference's approach point");
    if (!s.has("every_positions"))
      s.missing("every_positions", "revisit after every N measurement positions");
    s.read("every_positions", ref.everyPositions, Range{1.0, kMaxPositions}, "positions");
    s.read("samples", ref.samples, Range{1.0, kMaxSamples}, "");
    if (ref.samples > cfg.validation.maxFramesPerPosition) {
      s.bad("samples", "asks for more samples than sampling.max_frames_per_position allows frames");
    }
    s.finish();
    cfg.reference = ref;
  }

  if (const auto* t = r.table("finish")) {
    TableReader s(*t, "finish", issues, source);
    s.choice("lamp", cfg.finalLamp,
             {{"off", FinalLamp::Off}, {"on", FinalLamp::On}, {"unchanged", FinalLamp::Unchanged}});
    s.finish();
  }

  if (const auto* list = r.array("procedure")) {
    int number = 0;
    for (const auto& element : *list) {
      ++number;
      const auto* t = element.as_table();
      if (!t) {
        r.bad("procedure", "must be an array of tables ([[procedure]])");
        break;
      }
      Procedure p;
      readProcedure(*t, number, p, cfg, bench, issues, source);
      cfg.procedures.push_back(std::move(p));
    }
    if (list->empty()) r.bad("procedure", "must hold at least one procedure");
  } else if (!r.has("procedure")) {
    r.missing("procedure", "at least one [[procedure]] with a type");
  }
  r.finish();

  // Sequence names key the store's sequences: they must tell the procedures apart.
  for (std::size_t i = 0; i < cfg.procedures.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j) {
      if (cfg.procedures[i].name == cfg.procedures[j].name) {
        issues.add(cfg.procedures[i].line, 0, fmt::format("procedure[{}].name", i + 1),
                   fmt::format("procedure[{}].name \"{}\" is already used by procedure[{}]", i + 1,
                               detail::shorten(cfg.procedures[i].name), j + 1));
      }
    }
  }

  if (!issues.empty()) return tl::unexpected(issues.toError());
  return cfg;
}

}  // namespace sb::acq
