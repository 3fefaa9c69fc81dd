// End to end on the real byte path: the simulated sensor in its unthrottled benchmark mode ->
// served on a pseudo-terminal -> SerialTransport -> SensorLinkReceiver (FrameDecoder, clock
// estimate). Items are decoded frames per second of wall time; the ICD's 50 Hz is far below.

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "devices/sensor_link_receiver.h"
#include "devices/serial_transport.h"
#include "devices/sim/bench_truth.h"
#include "devices/sim/instrument_server.h"
#include "devices/sim/pty_endpoint.h"
#include "devices/sim/simulated_sensor.h"
#include "devices/sim/tcp_listener.h"
#include "devices/tcp_transport.h"

namespace sb::devices {
namespace {

using namespace std::chrono_literals;

class StillTruth final : public sim::BenchTruth {
 public:
  sim::FrameAngles trueAngles(Nanos) const override { return {}; }
  sim::StarLight starLight(Nanos) const override { return {true, 4.0, 560, 820}; }
};

void runPipeline(benchmark::State& state, bool overTcp) {
  SteadyClock clock;
  StillTruth truth;
  sim::SimulatedSensorOptions options;
  options.unthrottled = true;
  options.unthrottledBurst = 256;
  auto sensor = sim::SimulatedSensor::create(sim::SensorSimParams::calibrated(), options, truth, clock.now());
  if (!sensor) {
    state.SkipWithError(sensor.error().message.c_str());
    return;
  }
  std::vector<std::unique_ptr<DeviceEndpoint>> endpoints;
  std::unique_ptr<ByteTransport> host;
  if (overTcp) {
    auto listener = TcpListener::create(TcpListenerSettings{});
    if (!listener) {
      state.SkipWithError(listener.error().message.c_str());
      return;
    }
    host = std::make_unique<TcpTransport>(TcpSettings{"127.0.0.1", (*listener)->port(), 2000ms});
    endpoints.push_back(std::move(*listener));
  } else {
    const auto path =
        std::filesystem::temp_directory_path() / ("starbench-bench-" + std::to_string(::getpid())) / "sensor";
    auto pty = PtyEndpoint::create(PtySettings{path, 921600});
    if (!pty) {
      state.SkipWithError(pty.error().message.c_str());
      return;
    }
    host = std::make_unique<SerialTransport>(SerialSettings{(*pty)->address(), 921600});
    endpoints.push_back(std::move(*pty));
  }
  sim::InstrumentServerOptions serverOptions;
  serverOptions.name = "sensor";
  sim::InstrumentServer server(**sensor, std::move(endpoints), clock, serverOptions);
  server.start();
  SensorLinkReceiver receiver(std::move(host), clock);
  if (auto o = receiver.open(); !o) {
    state.SkipWithError(o.error().message.c_str());
    return;
  }
  std::uint64_t frames = 0;
  for (auto _ : state) {
    auto f = receiver.next(Nanos{2s});
    if (!f) {
      state.SkipWithError(f.error().message.c_str());
      break;
    }
    benchmark::DoNotOptimize(f->arrivedAt);
    ++frames;
  }
  server.stop();
  const auto c = receiver.counters();
  state.SetItemsProcessed(static_cast<std::int64_t>(frames));
  state.counters["crcErrors"] = static_cast<double>(c.crcErrors);
  state.counters["bytesDiscarded"] = static_cast<double>(c.bytesDiscarded);
  state.SetLabel(overTcp ? "sensor -> tcp -> decoder" : "sensor -> pty -> SerialTransport -> decoder");
}

void BM_PipelinePty(benchmark::State& state) {
  runPipeline(state, false);
}
BENCHMARK(BM_PipelinePty)->UseRealTime()->MinTime(2.0);

void BM_PipelineTcp(benchmark::State& state) {
  runPipeline(state, true);
}
BENCHMARK(BM_PipelineTcp)->UseRealTime()->MinTime(2.0);

}  // namespace
}  // namespace sb::devices
