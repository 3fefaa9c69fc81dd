#pragma once
// Helpers shared by the store's tests: a temporary directory and batches built from a known
// pattern, so a test can check every stored value against the one it wrote.

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "db/records.h"
#include "db/store.h"

namespace sb::db::testing {

class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "starbench-db-XXXXXX").string();
    char* made = mkdtemp(pattern.data());
    if (made == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = made;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path file(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline SessionInfo exampleSession() {
  SessionInfo info;
  info.campaignFileName = "scurve_outer.toml";
  info.campaignText = "[campaign]\nname = \"scurve outer\"\n";
  info.benchFileName = "lab_bench.toml";
  info.benchText = "[sensor]\nmodel = \"SS-1\"\n";
  info.softwareVersion = "0.1.0";
  info.turntableIdn = "ACME,TT-2,1234,1.0";
  info.starSimulatorIdn = "ACME,SIM-1,99,2.1";
  info.sensor = SensorIdentity{"SS-1", "SN042", 10.0, 50000};
  info.operatorName = "tester";
  info.notes = "notes, with \"quotes\"\nand a line break";
  info.startedUtc = "2026-12-13T10:00:00.000Z";
  return info;
}

// A store with one session and one sequence of it, in a folder of its own: what the session
// writer's tests write into.
struct SessionStoreFixture {
  TempDir dir;
  std::filesystem::path path = dir.file("bench.db");
  Store store = std::move(Store::open(path).value());
  SessionId session = store.createSession(exampleSession()).value();
  SequenceId sequence = store.addSequence({session, 0, "scurve_outer", "outer", "{}"}).value();
};

// The x centroid of sample `index` at position `ordinal`: distinct for every pair.
inline double patternX(std::int64_t ordinal, std::int64_t index) {
  return 500.0 + 0.25 * static_cast<double>(ordinal) + 0.001 * static_cast<double>(index);
}
inline double patternY(std::int64_t ordinal, std::int64_t index) {
  return 510.0 - 0.125 * static_cast<double>(ordinal) + 0.002 * static_cast<double>(index % 5);
}

inline PositionBatch patternBatch(SequenceId sequence, std::int64_t ordinal, int samples = 20) {
  PositionBatch batch;
  PositionRecord& p = batch.position;
  p.sequenceId = sequence;
  p.ordinal = ordinal;
  p.commandedOuterDeg = -5.0 + 0.5 * static_cast<double>(ordinal);
  p.commandedInnerDeg = 0.0;
  p.readbackOuterDeg = p.commandedOuterDeg + 1e-5;
  p.readbackInnerDeg = 0.0;
  p.starMagnitude = 4.0;
  p.starBandLoNm = 560;
  p.starBandHiNm = 820;
  p.starStatusBits = 3;
  p.settleTimeNs = 250'000'000;
  p.startedHostNs = 1'000'000'000 * ordinal;
  p.finishedHostNs = p.startedHostNs + 2'000'000'000;
  p.status = PositionStatus::Complete;
  p.attempts = 1;
  for (int i = 0; i < samples; ++i) {
    SampleRecord s;
    s.index = i;
    s.frameCounter = static_cast<std::uint32_t>(ordinal * 100 + i);
    s.sensorTimeUs = static_cast<std::uint64_t>(ordinal * 1'000'000 + i * 100'000);
    s.hostTimeNs = p.startedHostNs + std::int64_t{i} * 100'000'000;  // 64-bit: i * 1e8 overflows int past 21
    s.exposureUs = 50'000;
    s.sensorStatus = 0;
    s.starCount = 1;
    s.xPx = patternX(ordinal, i);
    s.yPx = patternY(ordinal, i);
    s.greySum = 12'000 + static_cast<std::uint32_t>(i);
    s.peak = 900;
    s.pixelCount = 9;
    s.flags = 0;
    batch.samples.push_back(s);
  }
  return batch;
}

inline std::string messageOf(const Error& error) {
  return error.describe();
}

}  // namespace sb::db::testing
