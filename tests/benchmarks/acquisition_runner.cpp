// The runner's own cost. Against the fake instruments on simulated time (zero wall-clock latency:
// every move, dwell and frame only advances the simulated clock), the wall time of a run is the
// runner's software overhead (plan walk, validation, batch building, the SessionWriter queue) plus
// the SQLite commits on the writer thread.
//   BM_RunnerOverheadPerPosition: wall time per position (target: median < 1 ms; counter
//     median_us_per_position, between positionDone events), with the
//     physical time it stands for (move + dwell + settle + N frames) as a counter.
//   BM_SCurveCampaign150x20: the paper's S-curve campaign, 150 positions x 20 samples
//     (target: < 2 s wall), on the fakes and on the simulated bench (SimBench + simulated sensor
//     behind LoopbackTransports, the real drivers and codecs, SimulatedClock).

#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <stdexcept>
#include <vector>

#include "../support/runner_fixture.h"
#include "acquisition/runner.h"
#include "devices/sensor_link_receiver.h"
#include "devices/sim/loopback_transport.h"
#include "devices/sim/sim_bench.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/star_simulator_driver.h"
#include "devices/turntable_driver.h"

namespace {

using namespace sb;

// Wall-clock time between consecutive positionDone events: the runner's cost per position as the
// sampling thread sees it (the SessionWriter commits on its own thread meanwhile).
class WallClockProgress final : public acq::ProgressSink {
 public:
  std::vector<double> perPositionUs;
  void sessionStarted(const acq::SessionStarted&) override { last_ = std::chrono::steady_clock::now(); }
  void sequenceStarted(const acq::SequenceStarted&) override {}
  void positionDone(const acq::PositionDone&) override {
    const auto now = std::chrono::steady_clock::now();
    perPositionUs.push_back(std::chrono::duration<double, std::micro>(now - last_).count());
    last_ = now;
  }
  void fault(const acq::FaultReported&) override {}
  void sessionFinished(const acq::SessionFinished&) override {}

 private:
  std::chrono::steady_clock::time_point last_;
};

acq::RunOutcome runOnce(const acq::Plan& plan, const acq::BenchConfig& bench, db::Store& store,
                        double& simulatedS, std::vector<double>& perPositionUs) {
  testing::FakeBench fake;
  fake.starSimulator.settle = std::chrono::milliseconds(0);
  WallClockProgress progress;
  std::atomic<bool> stop{false};
  acq::CampaignRunner runner(plan, bench, testing::instrumentsOf(fake), store, progress, stop);
  auto outcome = runner.run(testing::testSessionInfo());
  if (!outcome || outcome->status != db::SessionStatus::Completed) {
    throw std::runtime_error("benchmark campaign did not complete");
  }
  simulatedS = std::chrono::duration<double>(fake.clock.now()).count();
  perPositionUs.insert(perPositionUs.end(), progress.perPositionUs.begin(), progress.perPositionUs.end());
  return *outcome;
}

void runCampaign(benchmark::State& state, int count, int samples) {
  testing::RunnerTempDir dir;
  db::Store store = testing::openStore(dir.file("bench.sqlite"));
  const acq::BenchConfig bench = acq::defaultBenchConfig();
  const acq::Plan plan = testing::planFromText(testing::scurveCampaignText(count, samples), bench);
  double simulatedS = 0.0;
  long long positions = 0;
  std::vector<double> perPositionUs;
  for (auto _ : state) {
    const auto outcome = runOnce(plan, bench, store, simulatedS, perPositionUs);
    positions += outcome.positionsStored;
  }
  std::sort(perPositionUs.begin(), perPositionUs.end());
  if (!perPositionUs.empty()) {
    state.counters["median_us_per_position"] = perPositionUs[perPositionUs.size() / 2];
    state.counters["p99_us_per_position"] = perPositionUs[perPositionUs.size() * 99 / 100];
  }
  state.SetItemsProcessed(positions);
  // Whole run, wall clock, the writer's final flush included.
  state.counters["wall_us_per_position"] = benchmark::Counter(
      static_cast<double>(positions) * 1e-6, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["simulated_s_per_position"] = simulatedS / count;
  state.counters["simulated_s"] = simulatedS;
}

void BM_RunnerOverheadPerPosition(benchmark::State& state) {
  runCampaign(state, 50, 20);
}
BENCHMARK(BM_RunnerOverheadPerPosition)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Repetitions(5)
    ->ReportAggregatesOnly(true);

void BM_SCurveCampaign150x20(benchmark::State& state) {
  runCampaign(state, 150, 20);
}
BENCHMARK(BM_SCurveCampaign150x20)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The whole path of a reading on simulated time (render, encode, decode, validate, store), per
// sample of the 150 x 20 scan: the runner's thread's CPU and the wall time (the writer's thread
// commits beside it), divided by the 3000 samples. The simulated bench is built and torn down with
// the timers paused: its AngleErrorModel's dense search and the sensor's set-up are no part of a
// reading (the store is opened once, outside the loop).
struct SimBenchRig {
  explicit SimBenchRig(const devices::sim::SensorSimParams& params)
      : simBench(devices::sim::SimBenchSettings{}, clock),
        sensorInstrument(attachSensor(params)),
        turntable(std::make_unique<devices::sim::LoopbackTransport>(simBench.turntable(), clock, "turntable"),
                  clock),
        starSimulator(std::make_unique<devices::sim::LoopbackTransport>(simBench.starSimulator(), clock,
                                                                        "star_simulator"),
                      clock),
        link(std::make_unique<devices::sim::LoopbackTransport>(sensorInstrument, clock, "sensor"), clock) {}

  devices::sim::SimulatedInstrument& attachSensor(const devices::sim::SensorSimParams& params) {
    auto sensor = devices::sim::SimulatedSensor::create(params, devices::sim::SimulatedSensorOptions{},
                                                        simBench, clock.now());
    if (!sensor) throw std::runtime_error(sensor.error().describe());
    return simBench.attachSensor(std::move(*sensor));
  }

  devices::SimulatedClock clock;
  devices::sim::SimBench simBench;
  devices::sim::SimulatedInstrument& sensorInstrument;
  devices::TurntableDriver turntable;
  devices::StarSimulatorDriver starSimulator;
  devices::SensorLinkReceiver link;
};

void runSimBenchScan(benchmark::State& state, const devices::sim::SensorSimParams& params) {
  testing::RunnerTempDir dir;
  db::Store store = testing::openStore(dir.file("bench.sqlite"));
  const acq::BenchConfig bench = acq::defaultBenchConfig();
  const acq::Plan plan = testing::planFromText(testing::scurveCampaignText(150, 20), bench);
  double simulatedS = 0.0;
  for (auto _ : state) {
    state.PauseTiming();
    auto rig = std::make_unique<SimBenchRig>(params);
    acq::NullProgress progress;
    std::atomic<bool> stop{false};
    auto runner = std::make_unique<acq::CampaignRunner>(
        plan, bench, acq::Instruments{rig->turntable, rig->starSimulator, rig->link, rig->clock}, store,
        progress, stop);
    state.ResumeTiming();
    auto outcome = runner->run(testing::testSessionInfo());
    if (!outcome || outcome->status != db::SessionStatus::Completed) {
      throw std::runtime_error("benchmark campaign did not complete");
    }
    simulatedS = std::chrono::duration<double>(rig->clock.now()).count();
    state.PauseTiming();
    runner.reset();
    rig.reset();
    state.ResumeTiming();
  }
  state.counters["simulated_s"] = simulatedS;
  state.SetItemsProcessed(state.iterations() * 3000);  // readings: items_per_second is per wall second
}

void BM_SCurveCampaign150x20SimBench(benchmark::State& state) {
  runSimBenchScan(state, devices::sim::SensorSimParams{});
}
BENCHMARK(BM_SCurveCampaign150x20SimBench)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

// The lab preset (pixel map, L-shaped area, field optics): the embedded bench's sensor.
void BM_SCurveCampaign150x20SimBenchLab(benchmark::State& state) {
  runSimBenchScan(state, devices::sim::SensorSimParams::lab());
}
BENCHMARK(BM_SCurveCampaign150x20SimBenchLab)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
