#pragma once
// Shared by the runner's tests and benchmark: a temporary store, plans from campaign text, a
// progress sink that records events (and can request a stop), and a runner on the fake bench.

#include <stdlib.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "acquisition/bench_config.h"
#include "acquisition/campaign_config.h"
#include "acquisition/plan.h"
#include "acquisition/progress.h"
#include "acquisition/runner.h"
#include "db/store.h"
#include "fake_instruments.h"

namespace sb::testing {

class RunnerTempDir {
 public:
  RunnerTempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "starbench-runner-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~RunnerTempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  RunnerTempDir(const RunnerTempDir&) = delete;
  RunnerTempDir& operator=(const RunnerTempDir&) = delete;
  std::filesystem::path file(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// An S-curve campaign along the outer axis, from below, as the paper's (smaller when asked).
inline std::string scurveCampaignText(int count, int samples, const std::string& extra = "") {
  std::ostringstream s;
  s << "[campaign]\nname = \"runner-test\"\noperator = \"test\"\n"
    << "[star]\nmagnitude = 4.0\nband_nm = [560, 820]\n"
    << "[settling]\nextra_settle_ms = 500\nwait_star_stable = true\nstar_stable_timeout_ms = 5000\n"
    << "discard_early_exposures = true\n"
    << "[sampling]\nsamples = " << samples
    << "\nmax_frames_per_position = 100\nmax_attempts_per_position = 3\n"
    << "[finish]\nlamp = \"off\"\n"
    << extra << "[[procedure]]\ntype = \"scurve\"\nname = \"center-x\"\naxis = \"outer\"\nstart_deg = 0.0\n"
    << "step_deg = 0.0004\ncount = " << count << "\nhold_deg = 0.0\nsamples = " << samples
    << "\napproach = \"positive\"\novershoot_deg = 0.01\n"
    // Runner tests scan a fraction of a pixel: too short for an S-curve analysis, and not meant for one.
    << (count <= 50 ? "analyse = false\n" : "");
  return s.str();
}

inline acq::Plan planFromText(const std::string& text, const acq::BenchConfig& bench) {
  auto campaign = acq::parseCampaignConfig(text, "test.toml", bench);
  if (!campaign) throw std::runtime_error(campaign.error().describe());
  auto plan = acq::expandPlan(*campaign, bench);
  if (!plan) throw std::runtime_error(plan.error().describe());
  return std::move(*plan);
}

// Records every event; optionally calls `onPositionDone` (e.g. to request a stop).
class RecordingProgress final : public acq::ProgressSink {
 public:
  std::vector<acq::SessionStarted> started;
  std::vector<acq::SequenceStarted> sequences;
  std::vector<acq::PositionDone> positions;
  std::vector<acq::FaultReported> faults;
  std::vector<acq::SessionFinished> finished;
  std::function<void(const acq::PositionDone&)> onPositionDone;

  void sessionStarted(const acq::SessionStarted& e) override { started.push_back(e); }
  void sequenceStarted(const acq::SequenceStarted& e) override { sequences.push_back(e); }
  void positionDone(const acq::PositionDone& e) override {
    positions.push_back(e);
    if (onPositionDone) onPositionDone(e);
  }
  void fault(const acq::FaultReported& e) override { faults.push_back(e); }
  void sessionFinished(const acq::SessionFinished& e) override { finished.push_back(e); }
};

inline db::SessionInfo testSessionInfo() {
  db::SessionInfo info;
  info.campaignFileName = "test.toml";
  info.campaignText = "[campaign]\n";
  info.benchFileName = "sim.toml";
  info.benchText = "";
  info.softwareVersion = "test";
  return info;
}

inline acq::Instruments instrumentsOf(FakeBench& bench) {
  return acq::Instruments{bench.turntable, bench.starSimulator, bench.sensor, bench.clock};
}

inline db::Store openStore(const std::filesystem::path& path) {
  auto store = db::Store::open(path);
  if (!store) throw std::runtime_error(store.error().describe());
  return std::move(*store);
}

}  // namespace sb::testing
