// Memory of reading a stored session as the analysis' records (acq::readStoredSessionRecords;
// issue 8: bounded by the largest sequence, not the session), and of the whole analysis of it:
// the records read then analysed, against a sequence read and analysed at a time (issue 13). Two sessions
// with the same largest sequence (a 500-position scan plus its reference revisits) and 10x fewer sequences in
// one (stored_session.h, 10 units and 1), each read in a process of its own: the peak RSS growth (getrusage
// ru_maxrss after - before) and what stays allocated in the returned records (mallinfo2). The records
// themselves are one entry a position (about 100 bytes, the analysis needs them all); what must not grow with
// the session is everything else: the samples, of which db holds one position's at a time.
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
#include <stdexcept>

#include "acquisition/session_records.h"
#include "devices/sim/sensor_photometry.h"
#include "stored_session.h"
#include "streamed_analysis.h"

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

// What is measured: the records alone (issue 8), the records read and then analysed (`analyse`
// before issue 13), or a sequence read and analysed at a time (`analyse` since).
enum class Path { Records, ReadThenAnalyse, Streamed };
const char* pathName(Path p) {
  switch (p) {
    case Path::Records:
      return "records read";
    case Path::ReadThenAnalyse:
      return "records read, then analysed";
    case Path::Streamed:
      return "read and analysed a sequence at a time";
  }
  return "?";
}

void measure(const std::filesystem::path& storePath, db::SessionId session, int units, Path path) {
  // The bench text parsed as writeStoredSession parsed it; before the baseline, as it is not the read.
  const auto bench = perf::orThrow(
      acq::parseBenchConfig(acq::benchConfigToToml(acq::defaultBenchConfig()), "perf-bench.toml"), "bench");
  const long beforeKiB = maxRssKiB();
  const std::size_t heapBefore = mallinfo2().uordblks;
  std::size_t sequences = 0;
  std::size_t positions = 0;
  {
    // The store closed before the heap is counted again: what stays is the records (or the result).
    const db::Store store = testing::openStore(storePath);
    const auto summary = perf::orThrow(store.summary(session), "summary");
    sequences = static_cast<std::size_t>(summary.sequences);
    positions = static_cast<std::size_t>(summary.positions);
    if (path == Path::Streamed) {
      const auto analysed = perf::orThrow(perf::streamAndAnalyse(store, session, bench), "streamed analysis");
      if (!analysed.fieldTable || !analysed.calibration) throw std::runtime_error("incomplete analysis");
    } else {
      const acq::StoredSessionRecords read = perf::orThrow(
          acq::readStoredSessionRecords(store, session, bench, devices::sim::onAxisPhotometry), "read");
      if (path == Path::ReadThenAnalyse) {
        const auto analysed = perf::orThrow(analysis::analyseSession(read.records), "analysis");
        if (!analysed.fieldTable || !analysed.calibration) throw std::runtime_error("incomplete analysis");
      } else {
        const std::size_t heapKept = mallinfo2().uordblks;
        fmt::print("  (records kept: {:.1f} MiB, {:.0f} B a position)\n",
                   static_cast<double>(heapKept - heapBefore) / (1024.0 * 1024.0),
                   static_cast<double>(heapKept - heapBefore) / static_cast<double>(positions));
      }
    }
  }
  const long afterKiB = maxRssKiB();
  const double peakMiB = static_cast<double>(afterKiB - beforeKiB) / 1024.0;
  fmt::print("| {} | {} | {} | {} | {:.1f} | {:.1f} |\n", pathName(path), units, sequences, positions,
             static_cast<double>(beforeKiB) / 1024.0, peakMiB);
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
      "| path | units | sequences | positions | RSS before (MiB) | peak RSS growth (MiB) |\n"
      "|---|---|---|---|---|---|\n");
  for (const Path path : {Path::Records, Path::ReadThenAnalyse, Path::Streamed}) {
    db::SessionId session = 1;
    for (const int units : kUnits) {
      if (!inChild([&] { measure(storePath, session, units, path); })) {
        fmt::print(stderr, "perf_acquisition_memory: session {} ({}) failed\n", session, pathName(path));
        return 1;
      }
      ++session;
    }
  }
  return 0;
}
