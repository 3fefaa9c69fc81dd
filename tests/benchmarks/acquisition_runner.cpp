// The runner's own cost. Against the fake instruments on simulated time (zero wall-clock latency:
// every move, dwell and frame only advances the simulated clock), the wall time of a run is the
// runner's software overhead (plan walk, validation, batch building, the SessionWriter queue) plus
// the SQLite commits on the writer thread.
//   BM_RunnerOverheadPerPosition: wall time per position (target: median < 1 ms), with the
//     physical time it stands for (move + dwell + settle + N frames) as a counter.
//   BM_SCurveCampaign150x20: the paper's S-curve campaign, 150 positions x 20 samples
//     (target: < 2 s wall).

#include <benchmark/benchmark.h>

#include <atomic>
#include <chrono>

#include "../support/runner_fixture.h"
#include "acquisition/runner.h"

namespace {

using namespace sb;

acq::RunOutcome runOnce(const acq::Plan& plan, const acq::BenchConfig& bench, db::Store& store,
                        double& simulatedS) {
  testing::FakeBench fake;
  fake.starSimulator.settle = std::chrono::milliseconds(0);
  acq::NullProgress progress;
  std::atomic<bool> stop{false};
  acq::CampaignRunner runner(plan, bench, testing::instrumentsOf(fake), store, progress, stop);
  auto outcome = runner.run(testing::testSessionInfo());
  if (!outcome || outcome->status != db::SessionStatus::Completed) {
    throw std::runtime_error("benchmark campaign did not complete");
  }
  simulatedS = std::chrono::duration<double>(fake.clock.now()).count();
  return *outcome;
}

void runCampaign(benchmark::State& state, int count, int samples) {
  testing::RunnerTempDir dir;
  db::Store store = testing::openStore(dir.file("bench.sqlite"));
  const acq::BenchConfig bench = acq::defaultBenchConfig();
  const acq::Plan plan = testing::planFromText(testing::scurveCampaignText(count, samples), bench);
  double simulatedS = 0.0;
  long long positions = 0;
  for (auto _ : state) {
    const auto outcome = runOnce(plan, bench, store, simulatedS);
    positions += outcome.positionsStored;
  }
  state.SetItemsProcessed(positions);
  state.counters["us_per_position"] =
      benchmark::Counter(static_cast<double>(positions) * 1e-6, benchmark::Counter::kIsRate |
                                                                     benchmark::Counter::kInvert);
  state.counters["simulated_s_per_position"] = simulatedS / count;
  state.counters["simulated_s"] = simulatedS;
}

void BM_RunnerOverheadPerPosition(benchmark::State& state) {
  runCampaign(state, 50, 20);
}
BENCHMARK(BM_RunnerOverheadPerPosition)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_SCurveCampaign150x20(benchmark::State& state) {
  runCampaign(state, 150, 20);
}
BENCHMARK(BM_SCurveCampaign150x20)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
