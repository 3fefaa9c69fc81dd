// Insert rate of the session store through the SessionWriter path, positions of 20 samples as a
// campaign writes them. Target: >= 100,000 samples/s.
// - Insert: 100 positions queued at once and flushed, as on simulated time: the writer thread
//   finds a queue and commits groups (counter positions_per_transaction).
// - LonePositions: each position flushed before the next, as on a real-time bench: one
//   transaction per position, the cost group commit does not remove.

#include <benchmark/benchmark.h>
#include <stdlib.h>

#include <algorithm>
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

void writePositions(benchmark::State& state, int positionsPerFlush) {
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
      // One iteration = the positions written and committed (flush included in the time).
      for (int i = 0; i < positionsPerFlush; ++i) {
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
    const WriterStats stats = (*writer)->stats();
    state.counters["positions_per_transaction"] =
        static_cast<double>(stats.positionsCommitted) /
        static_cast<double>(std::max<std::int64_t>(1, stats.transactionsCommitted));
  }
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
}
void BM_SessionWriterInsert(benchmark::State& state) {
  writePositions(state, 100);
}
void BM_SessionWriterLonePositions(benchmark::State& state) {
  writePositions(state, 1);
}
// Wall-clock rate: what a campaign sees on this machine as loaded as it is now.
BENCHMARK(BM_SessionWriterInsert)->Arg(20)->Unit(benchmark::kMillisecond)->UseRealTime();
// Rate per CPU-second of the whole process (caller and writer thread): the capacity on an unshared
// core, since on a shared machine the wall-clock figure mostly measures the other jobs.
BENCHMARK(BM_SessionWriterInsert)->Arg(20)->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
BENCHMARK(BM_SessionWriterLonePositions)->Arg(20)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();

}  // namespace
