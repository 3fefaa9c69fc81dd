// Sensor frame decoding throughput on a realistic stream: star lists of 1 - 3 stars at the frame
// rate and a health frame every fifth frame (5 Hz, once a second), fed in 4 KiB reads.
// Goal: >= 200 MB/s.

#include <benchmark/benchmark.h>

#include <cstdint>
#include <random>
#include <vector>

#include "devices/sensor_codec.h"

namespace {

using namespace sb::devices;

std::vector<std::uint8_t> realisticStream(std::size_t targetBytes) {
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> px(0.0, 1023.0);
  std::uniform_int_distribution<int> stars(1, 3);
  std::vector<std::uint8_t> stream;
  std::uint32_t counter = 0;
  std::uint64_t timeUs = 1'000'000;
  while (stream.size() < targetBytes) {
    StarList list;
    list.frameCounter = counter++;
    list.exposureMidUs = timeUs;
    list.exposureUs = 140'000;
    const int k = stars(rng);
    for (int i = 0; i < k; ++i) list.stars.push_back(StarRecord{px(rng), px(rng), 5000, 900, 9, 0});
    (void)sensor_codec::encodeInto(SensorFrame{list}, stream);
    if (counter % 5 == 0) {
      (void)sensor_codec::encodeInto(SensorFrame{HealthFrame{timeUs, 2150, 0, 0}}, stream);
    }
    timeUs += 200'000;
  }
  return stream;
}

void BM_DecodeRealisticStream4KiB(benchmark::State& state) {
  const std::vector<std::uint8_t> stream = realisticStream(8u << 20);
  constexpr std::size_t kChunk = 4096;
  std::vector<ReceivedFrame> out;
  out.reserve(4096);
  std::uint64_t frames = 0;
  for (auto _ : state) {
    sensor_codec::FrameDecoder decoder;
    Nanos t{0};
    for (std::size_t offset = 0; offset < stream.size(); offset += kChunk) {
      const std::size_t size = std::min(kChunk, stream.size() - offset);
      out.clear();
      decoder.feed(std::span(stream).subspan(offset, size), t, out);
      t += Nanos{20'000};
      benchmark::DoNotOptimize(out.data());
    }
    frames += decoder.counters().framesAccepted;
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * stream.size()));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DecodeRealisticStream4KiB)->Unit(benchmark::kMillisecond);

void BM_Crc16(benchmark::State& state) {
  std::vector<std::uint8_t> bytes(4096);
  for (std::size_t i = 0; i < bytes.size(); ++i) bytes[i] = static_cast<std::uint8_t>(i * 31);
  for (auto _ : state) benchmark::DoNotOptimize(sensor_codec::crc16(bytes));
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_Crc16);

}  // namespace
