// Insert rate of the session store through the SessionWriter path: one transaction (commit) per
// position of 20 samples, as a campaign writes. Target: >= 100,000 samples/s.

#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <filesystem>
#include <string>

#include "db/session_writer.h"
#include "db/store.h"

namespace {

using namespace sb::db;

PositionBatch makeBatch(SequenceId sequence, std::int64_t ordinal, int samples) {
  PositionBatch batch;
  batch.position.sequenceId = sequence;
  batch.position.ordinal = ordinal;
  batch.position.commandedOuterDeg = 0.01 * static_cast<double>(ordinal);
  batch.position.readbackOuterDeg = batch.position.commandedOuterDeg;
  batch.position.readbackInnerDeg = 0.0;
  batch.position.settleTimeNs = 200'000'000;
  for (int i = 0; i < samples; ++i) {
    SampleRecord s;
    s.index = i;
    s.frameCounter = static_cast<std::uint32_t>(ordinal * samples + i);
    s.sensorTimeUs = static_cast<std::uint64_t>(s.frameCounter) * 100'000;
    s.hostTimeNs = static_cast<std::int64_t>(s.frameCounter) * 100'000'000;
    s.exposureUs = 50'000;
    s.starCount = 1;
    s.xPx = 511.5 + 0.001 * i;
    s.yPx = 511.5 - 0.001 * i;
    s.greySum = 12'000;
    s.peak = 900;
    s.pixelCount = 9;
    batch.samples.push_back(s);
  }
  return batch;
}

void BM_SessionWriterInsert(benchmark::State& state) {
  const int samplesPerPosition = static_cast<int>(state.range(0));
  std::string pattern = (std::filesystem::temp_directory_path() / "starbench-bench-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    state.SkipWithError("mkdtemp failed");
    return;
  }
  const std::filesystem::path dir = pattern;
  const auto path = dir / "bench.db";
  {
    auto store = Store::open(path);
    if (!store) {
      state.SkipWithError(store.error().describe().c_str());
      return;
    }
    const SessionId session = *store->createSession(SessionInfo{});
    const SequenceId sequence = *store->addSequence({session, 0, "scurve_outer", "outer", "{}"});
    auto writer = SessionWriter::open(path, session);
    if (!writer) {
      state.SkipWithError(writer.error().describe().c_str());
      return;
    }
    std::int64_t ordinal = 0;
    for (auto _ : state) {
      // One iteration = 100 positions written and committed (flush included in the time).
      for (int i = 0; i < 100; ++i) {
        if (!(*writer)->writePosition(makeBatch(sequence, ordinal++, samplesPerPosition))) {
          state.SkipWithError("writePosition failed");
          break;
        }
      }
      if (!(*writer)->flush()) state.SkipWithError("flush failed");
    }
    (void)(*writer)->close();
    state.SetItemsProcessed(ordinal * samplesPerPosition);
    state.counters["positions_per_s"] =
        benchmark::Counter(static_cast<double>(ordinal), benchmark::Counter::kIsRate);
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}
// Wall-clock rate: what a campaign sees on this machine as loaded as it is now.
BENCHMARK(BM_SessionWriterInsert)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime();
// Rate per CPU-second of the whole process (caller and writer thread): the capacity on an unshared
// core, since on a shared machine the wall-clock figure mostly measures the other jobs.
BENCHMARK(BM_SessionWriterInsert)->Arg(20)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();

}  // namespace
