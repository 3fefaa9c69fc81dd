#include "acquisition/campaign_config.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "config_reader.h"
#include "procedures/procedure_common.h"

namespace sb::acq {

using detail::checkAngle;
using detail::formatNumber;
using detail::Range;
using detail::TableReader;

std::string_view toString(FinalLamp lamp) {
  return nameOf(kFinalLampNames, lamp);
}

std::string_view toString(SettleMode mode) {
  return nameOf(kSettleModeNames, mode);
}

Result<CampaignConfig> loadCampaignConfig(const std::filesystem::path& path, const BenchConfig& bench) {
  auto text = readTextFile(path);
  if (!text) return tl::unexpected(text.error());
  return parseCampaignConfig(*text, path.string(), bench);
}

namespace {

constexpr int kMaxSamples = 100000;

// "a", "b", "c" `last` "d"
std::string quotedKinds(std::string_view last) {
  const auto kinds = procedureKinds();
  std::string out;
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    if (i > 0) out += i + 1 == kinds.size() ? std::string(last) : ", ";
    out += fmt::format("\"{}\"", kinds[i]);
  }
  return out;
}

void readProcedure(const toml::table& t, int number, Procedure& p, const CampaignConfig& campaign,
                   const BenchConfig& bench, ConfigIssues& issues, const detail::SourceText& text) {
  TableReader r(t, fmt::format("procedure[{}]", number), issues, text);
  p.line = r.line();
  p.samples = campaign.defaultSamples;
  if (!r.has("type")) {
    // No finish(): the other keys depend on the type, unknown-key reports would mislead.
    r.missing("type", quotedKinds(" or "));
    return;
  }
  const auto type = r.string("type");
  if (!type) return;
  auto spec = procedureOfKind(*type);
  if (!spec) {
    r.bad("type", "is not one of " + quotedKinds(", "));
    return;
  }
  p.spec = std::move(*spec);

  p.name = fmt::format("{}-{}", p.kind(), number);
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
  // The kind decides the side its positions are approached from by default.
  p.approach = std::visit([](const auto& s) { return std::decay_t<decltype(s)>::kDefaultApproach; }, p.spec);
  r.choice("approach", p.approach, kApproachNames);
  if (p.approach == Approach::Direct) {
    if (r.has("overshoot_deg")) r.bad("overshoot_deg", "needs approach = \"positive\" or \"negative\"");
    p.overshootDeg = 0.0;
  } else {
    p.overshootDeg = 0.01;
    if (const auto o = r.number("overshoot_deg")) {
      if (*o < kTurntableResolutionDeg || *o > 10.0) {
        r.bad("overshoot_deg", "is outside 0.00001 .. 10 deg (an approach needs an overshoot)");
      } else {
        p.overshootDeg = *o;
      }
    }
  }

  r.read("analyse", p.analyse);
  std::visit([&](auto& s) { s.read(r, p, bench); }, p.spec);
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
    SettlingPolicy& p = cfg.settling;
    s.choice("mode", p.mode, kSettleModeNames);
    // Each mode's keys only with it: a key the mode ignores would say something the run does not do.
    const bool adaptive = p.mode == SettleMode::Adaptive;
    if (adaptive && s.has("extra_settle_ms")) {
      s.bad("extra_settle_ms",
            "is the fixed mode's wait; mode = \"adaptive\" samples once the stream has settled "
            "(max_settle_ms caps the wait): remove it or set mode = \"fixed\"");
    }
    for (const char* key : {"window_frames", "drift_fraction", "max_variance_ratio", "noise_positions",
                            "max_settle_ms", "keep_test_frames"}) {
      if (!adaptive && s.has(key)) s.bad(key, "applies to mode = \"adaptive\" only");
    }
    if (!adaptive) s.readMs("extra_settle_ms", p.extraSettle, Range{0.0, 600000.0});
    if (adaptive) {
      s.read("window_frames", p.adaptive.windowFrames, Range{2.0, 50.0}, "frames");
      s.read("drift_fraction", p.adaptive.driftFraction, Range{0.05, 5.0}, "");
      s.read("max_variance_ratio", p.adaptive.maxVarianceRatio, Range{1.1, 100.0}, "");
      s.read("noise_positions", p.adaptive.noisePositions, Range{1.0, 1000.0}, "positions");
      s.readMs("max_settle_ms", p.adaptive.maxSettle, Range{1.0, 600000.0});
      s.read("keep_test_frames", p.adaptive.keepTestFrames);
    }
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
    s.read("every_positions", ref.everyPositions, Range{1.0, detail::kMaxPositions}, "positions");
    s.read("samples", ref.samples, Range{1.0, kMaxSamples}, "");
    if (ref.samples > cfg.validation.maxFramesPerPosition) {
      s.bad("samples", "asks for more samples than sampling.max_frames_per_position allows frames");
    }
    s.finish();
    cfg.reference = ref;
  }

  if (const auto* t = r.table("finish")) {
    TableReader s(*t, "finish", issues, source);
    s.choice("lamp", cfg.finalLamp, kFinalLampNames);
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
