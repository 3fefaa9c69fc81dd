// Memory of reading a stored session as the analysis' records (acq::readStoredSessionRecords;
// issue 8: bounded by the largest sequence, not the session). Two sessions with the same largest
// sequence (a 500-position scan plus its reference revisits) and 10x fewer sequences in one
// (stored_session.h, 10 units and 1), each read in a process of its own: the peak RSS growth
// (getrusage ru_maxrss after - before) and what stays allocated in the returned records
// (mallinfo2). The records themselves are one entry a position (about 100 bytes, the analysis
// needs them all); what must not grow with the session is everything else: the samples, of which
// db holds one position's at a time.
//
// ru_maxrss is the process's high-water mark, and a child inherits its parent's (fork copies the
// page tables, exec keeps the maximum): so the sessions are written in one child process and each
// is read in another, forked from this process, which stays small throughout.
//   perf_acquisition_memory [DIR]   (DIR: where the store goes; default a temporary directory)

#include <fmt/format.h>
#include <malloc.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <functional>
#include <memory>

#include "acquisition/session_records.h"
#include "devices/sim/sensor_photometry.h"
#include "stored_session.h"

namespace {

using namespace sb;

constexpr int kUnits[] = {1, 10};

long maxRssKiB() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss;
}

// Runs `body` in a child process; false when the child failed (its message is on stderr).
bool inChild(const std::function<void()>& body) {
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    try {
      body();
      std::fflush(stdout);
      std::_Exit(0);
    } catch (const std::exception& e) {
      fmt::print(stderr, "{}\n", e.what());
      std::_Exit(1);
    }
  }
  int status = 0;
  if (waitpid(pid, &status, 0) != pid) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void measure(const std::filesystem::path& storePath, db::SessionId session, int units) {
  // The bench text parsed as writeStoredSession parsed it; before the baseline, as it is not the read.
  const auto bench = perf::orThrow(
      acq::parseBenchConfig(acq::benchConfigToToml(acq::defaultBenchConfig()), "perf-bench.toml"), "bench");
  const long beforeKiB = maxRssKiB();
  const std::size_t heapBefore = mallinfo2().uordblks;
  // The store closed before the heap is counted again: what stays is the records alone.
  const acq::StoredSessionRecords read = [&] {
    const db::Store store = testing::openStore(storePath);
    return perf::orThrow(acq::readStoredSessionRecords(store, session, bench, devices::sim::onAxisPhotometry),
                         "read session records");
  }();
  const long afterKiB = maxRssKiB();
  const std::size_t heapAfter = mallinfo2().uordblks;
  std::size_t positions = 0;
  std::size_t samples = 0;
  for (const auto& sequence : read.records.sequences) {
    positions += sequence.positions.size();
    for (const auto& position : sequence.positions) samples += position.stats.count;
  }
  const double peakMiB = static_cast<double>(afterKiB - beforeKiB) / 1024.0;
  const double keptMiB = static_cast<double>(heapAfter - heapBefore) / (1024.0 * 1024.0);
  // For scale: the session's samples as db::SampleRecord, were they all held at once.
  const double allSamplesMiB = static_cast<double>(samples * sizeof(db::SampleRecord)) / (1024.0 * 1024.0);
  fmt::print("| {} | {} | {} | {} | {:.1f} | {:.1f} | {:.1f} | {:.0f} | {:.1f} | {:.1f} |\n", units,
             read.records.sequences.size(), positions, samples, static_cast<double>(beforeKiB) / 1024.0,
             peakMiB, keptMiB, keptMiB * 1024.0 * 1024.0 / static_cast<double>(positions), peakMiB - keptMiB,
             allSamplesMiB);
}

}  // namespace

int main(int argc, char** argv) {
  std::unique_ptr<testing::RunnerTempDir> temporary;
  std::filesystem::path storePath;
  if (argc > 1) {
    storePath = std::filesystem::path(argv[1]) / "perf-memory.sqlite";
    std::filesystem::remove(storePath);
  } else {
    temporary = std::make_unique<testing::RunnerTempDir>();
    storePath = temporary->file("perf-memory.sqlite");
  }
  // Sessions 1, 2, ... in kUnits' order.
  if (!inChild([&] {
        for (const int units : kUnits) {
          const perf::StoredSession stored = perf::writeStoredSession(storePath, units);
          fmt::print("session {}: {} units, {} samples, largest sequence {} positions\n", stored.session,
                     units, stored.samples, stored.largestSequencePositions);
        }
      })) {
    fmt::print(stderr, "perf_acquisition_memory: writing the sessions failed\n");
    return 1;
  }
  fmt::print(
      "| units | sequences | positions | samples | RSS before (MiB) | peak RSS growth (MiB) | records kept "
      "(MiB) | "
      "bytes kept a position | transient (MiB) | all samples at once (MiB) |\n"
      "|---|---|---|---|---|---|---|---|---|---|\n");
  db::SessionId session = 1;
  for (const int units : kUnits) {
    if (!inChild([&] { measure(storePath, session, units); })) {
      fmt::print(stderr, "perf_acquisition_memory: reading session {} failed\n", session);
      return 1;
    }
    ++session;
  }
  return 0;
}
