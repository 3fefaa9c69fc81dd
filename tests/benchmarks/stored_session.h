#pragma once
// A large stored session for the analysis speed and memory figures (issue 8, "Speed"): `units`
// blocks of 5,000 measurement positions (S-curve scans of 250 and 500 positions along x and y at
// field points, random positions), plus the centre scans (150 each), a 9 x 9 grid and reference
// revisits every 150 positions; 20 samples a position. 10 units: 50,381 positions, 1.0 M samples.
//
// How it is made, and why so: a real campaign on the fake or simulated bench costs 0.6 ms a
// position or more (minutes for 1 M samples, and the fake bench's centroids are a straight line
// with no S-curve), so the session is written directly, but only through what a run itself uses:
// the campaign text below is parsed and expanded by acquisition into the plan, the bench text is
// benchConfigToToml(defaultBenchConfig()) parsed back, the sequences are added as the runner adds
// them and every position of the plan, reference revisits included, goes through db::SessionWriter
// with its 20 samples. Each sample is where the bench geometry images the star, plus a sine
// S-curve of the size the paper measured and per-sample noise, so the analysis does all its real
// work (fits, compensation, Table 2, random error, calibration) and not an early NotComputed.
// What the analysis never reads (link counters, clock estimates, health frames) is not written.

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "../support/runner_fixture.h"
#include "acquisition/bench_config.h"
#include "acquisition/bench_config_text.h"
#include "acquisition/plan.h"
#include "analysis/random.h"
#include "db/session_writer.h"
#include "db/store.h"
#include "devices/turntable.h"

namespace sb::perf {

struct StoredSession {
  db::SessionId session = 0;
  acq::BenchConfig bench;  // parsed from the session's stored bench text
  std::size_t sequences = 0;
  long long positions = 0;
  long long samples = 0;
  std::size_t largestSequencePositions = 0;
};

inline void appendFieldScans(std::ostringstream& s, const std::string& name, const char* axis, int count,
                             const std::vector<double>& fieldOuterDeg, double fieldInnerDeg) {
  s << "[[procedure]]\ntype = \"scurve_field\"\nname = \"" << name << "\"\naxis = \"" << axis
    << "\"\nfield_outer_deg = [";
  for (std::size_t i = 0; i < fieldOuterDeg.size(); ++i) s << (i == 0 ? "" : ", ") << fieldOuterDeg[i];
  s << "]\nfield_inner_deg = " << fieldInnerDeg << "\nstart_deg = 0.0\nstep_deg = 0.0004\ncount = " << count
    << "\napproach = \"positive\"\novershoot_deg = 0.01\n";
}

// The campaign of `units` blocks (see the top of the file); every field point differs, so each
// scan is its own Table 2 row.
inline std::string storedSessionCampaignText(int units) {
  std::ostringstream s;
  s << "[campaign]\nname = \"perf-session\"\noperator = \"perf\"\n"
    << "[star]\nmagnitude = 4.0\nband_nm = [560, 820]\n"
    << "[settling]\nextra_settle_ms = 500\nwait_star_stable = true\nstar_stable_timeout_ms = 5000\n"
    << "discard_early_exposures = true\n"
    << "[sampling]\nsamples = 20\nmax_frames_per_position = 100\nmax_attempts_per_position = 3\n"
    << "[finish]\nlamp = \"off\"\n"
    << "[reference]\nouter_deg = 0.0\ninner_deg = 0.0\nevery_positions = 150\nsamples = 20\n";
  for (const auto& [name, axis] : {std::pair{"center-x", "outer"}, std::pair{"center-y", "inner"}}) {
    s << "[[procedure]]\ntype = \"scurve\"\nname = \"" << name << "\"\naxis = \"" << axis
      << "\"\nstart_deg = 0.0\nstep_deg = 0.0004\ncount = 150\nhold_deg = 0.0\napproach = \"positive\"\n"
      << "overshoot_deg = 0.01\n";
  }
  for (int u = 0; u < units; ++u) {
    const double shift = 0.35 * u;
    const double inner = -5.0 + u;
    const std::string prefix = fmt::format("u{}", u);
    appendFieldScans(s, prefix + "-x500", "outer", 500, {-6.0 + shift, 1.0 + shift}, inner);
    appendFieldScans(s, prefix + "-y500", "inner", 500, {-3.0 + shift, 2.0 + shift}, inner);
    appendFieldScans(s, prefix + "-x250", "outer", 250,
                     {-7.0 + shift, -3.0 + shift, 1.0 + shift, 4.0 + shift}, inner + 0.5);
    appendFieldScans(s, prefix + "-y250", "inner", 250,
                     {-7.0 + shift, -3.0 + shift, 1.0 + shift, 4.0 + shift}, inner + 0.5);
    for (const char* part : {"a", "b"}) {
      s << "[[procedure]]\ntype = \"random_positions\"\nname = \"" << prefix << "-random-" << part
        << "\"\ncount = 500\nseed = " << 2 * u + (part[0] - 'a') + 1
        << "\nouter_min_deg = -9.0\nouter_max_deg = 9.0\ninner_min_deg = -9.0\ninner_max_deg = 9.0\n";
    }
  }
  s << "[[procedure]]\ntype = \"grid\"\nname = \"calibration\"\nouter_min_deg = -8.0\nouter_max_deg = 8.0\n"
    << "outer_step_deg = 2.0\ninner_min_deg = -8.0\ninner_max_deg = 8.0\ninner_step_deg = 2.0\n"
    << "approach = \"positive\"\novershoot_deg = 0.05\n";
  return s.str();
}

template <typename T>
T orThrow(Result<T> result, const char* what) {
  if (!result) throw std::runtime_error(std::string(what) + ": " + result.error().describe());
  return std::move(*result);
}

inline void orThrow(const Status& status, const char* what) {
  if (!status) throw std::runtime_error(std::string(what) + ": " + status.error().describe());
}

// The 20 samples of one position: the geometry's image point, the S-curve, noise.
inline std::vector<db::SampleRecord> positionSamples(const analysis::BenchGeometry& geometry,
                                                     const acq::PlannedPosition& position,
                                                     std::int64_t startNs, std::uint32_t& frameCounter,
                                                     analysis::Random& rng) {
  const auto truth = orThrow(geometry.imagePoint(position.outerDeg, position.innerDeg), "image point");
  // Amplitudes and phases of the order of the paper's centre scans (0.05 px), noise its 0.0036 px.
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  const double x = truth.xPx + 0.05 * std::sin(kTwoPi * truth.xPx - 2.5);
  const double y = truth.yPx + 0.04 * std::sin(kTwoPi * truth.yPx + 1.1);
  std::vector<db::SampleRecord> samples(static_cast<std::size_t>(position.samples));
  for (std::size_t i = 0; i < samples.size(); ++i) {
    db::SampleRecord& sample = samples[i];
    sample.index = static_cast<std::int64_t>(i);
    sample.frameCounter = frameCounter++;
    sample.hostTimeNs = startNs + 600'000'000 + static_cast<std::int64_t>(i) * 200'000'000;  // 5 Hz
    sample.sensorTimeUs = static_cast<std::uint64_t>(sample.hostTimeNs / 1000);
    sample.exposureUs = 140'000;
    sample.starCount = 1;
    sample.xPx = x + rng.normal(0.0, 0.0036);
    sample.yPx = y + rng.normal(0.0, 0.0036);
    sample.greySum = 12'000;
    sample.peak = 900;
    sample.pixelCount = 9;
  }
  return samples;
}

// Writes the session of `units` blocks into the store at `storePath` (created when missing).
inline StoredSession writeStoredSession(const std::filesystem::path& storePath, int units) {
  const std::string benchText = acq::benchConfigToToml(acq::defaultBenchConfig());
  StoredSession out;
  out.bench = orThrow(acq::parseBenchConfig(benchText, "perf-bench.toml"), "stored bench text");
  const std::string campaignText = storedSessionCampaignText(units);
  const acq::Plan plan = testing::planFromText(campaignText, out.bench);
  const auto geometry = orThrow(acq::benchGeometry(out.bench), "bench geometry");

  db::Store store = testing::openStore(storePath);
  db::SessionInfo info;
  info.campaignFileName = "perf-session.toml";
  info.campaignText = campaignText;
  info.benchFileName = "perf-bench.toml";
  info.benchText = benchText;
  info.softwareVersion = "perf";
  out.session = orThrow(store.createSession(info), "create session");
  std::vector<db::SequenceId> sequenceIds;
  for (const acq::PlannedSequence& sequence : plan.sequences) {
    // As the runner stores a sequence (runner.cpp): "both" when no single axis is scanned.
    const std::string axis = sequence.scannedAxis ? devices::axisName(*sequence.scannedAxis) : "both";
    const std::string parameters = sequence.parametersJson.empty() ? "{}" : sequence.parametersJson;
    sequenceIds.push_back(orThrow(
        store.addSequence(db::SequenceInfo{out.session, sequence.index, sequence.name, axis, parameters}),
        "add sequence"));
  }

  auto writer = orThrow(db::SessionWriter::open(storePath, out.session), "session writer");
  analysis::Random rng(static_cast<std::uint64_t>(units));
  std::uint32_t frameCounter = 0;
  std::int64_t startNs = 0;
  for (std::size_t s = 0; s < plan.sequences.size(); ++s) {
    const acq::PlannedSequence& sequence = plan.sequences[s];
    out.largestSequencePositions = std::max(out.largestSequencePositions, sequence.positions.size());
    for (const acq::PlannedPosition& position : sequence.positions) {
      db::PositionBatch batch;
      db::PositionRecord& p = batch.position;
      p.sequenceId = sequenceIds[s];
      p.ordinal = position.ordinal;
      p.commandedOuterDeg = position.outerDeg;
      p.commandedInnerDeg = position.innerDeg;
      p.readbackOuterDeg = position.outerDeg;
      p.readbackInnerDeg = position.innerDeg;
      p.settleTimeNs = 500'000'000;
      p.startedHostNs = startNs;
      batch.samples = positionSamples(geometry, position, startNs, frameCounter, rng);
      startNs += 4'800'000'000;  // the paper's scan: 12 min for 150 positions
      p.finishedHostNs = startNs - 1;
      out.samples += static_cast<long long>(batch.samples.size());
      orThrow(writer->writePosition(std::move(batch)), "write position");
    }
    out.positions += static_cast<long long>(sequence.positions.size());
  }
  orThrow(writer->close(), "close the session writer");
  orThrow(store.setSessionStatus(out.session, db::SessionStatus::Completed, ""), "complete the session");
  orThrow(store.releaseSession(out.session), "release the session");
  out.sequences = plan.sequences.size();
  return out;
}

}  // namespace sb::perf
