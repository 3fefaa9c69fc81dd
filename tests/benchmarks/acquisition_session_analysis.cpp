// The whole analysis of a stored session of 1 M samples (issue 8: under 1 s): (a) reading it as the
// analysis' records (acq::readStoredSessionRecords: db's streaming replay, summarize() over every
// sample, labels from the re-expanded stored campaign), (b) analysis::analyseSession on those
// records, (c) both, as `starbench analyse` does them. Argument: the session's units
// (stored_session.h), 10 = 50,381 positions, 1.0 M samples; 1 = a tenth, to show the scaling.
// The sessions are written once per process, before the first timed iteration (tens of seconds:
// one SessionWriter commit a position). Every read runs from the OS's page cache once warm.
// Memory during (a): perf_acquisition_memory (memory_session_records.cpp).

#include <benchmark/benchmark.h>

#include <map>
#include <memory>

#include "acquisition/session_records.h"
#include "analysis/session_analysis.h"
#include "devices/sim/sensor_photometry.h"
#include "stored_session.h"
#include "streamed_analysis.h"

namespace {

using namespace sb;

class Sessions {
 public:
  const perf::StoredSession& session(int units) {
    auto it = sessions_.find(units);
    if (it == sessions_.end()) it = sessions_.emplace(units, perf::writeStoredSession(path_, units)).first;
    return it->second;
  }
  const db::Store& store() {
    if (!store_) store_ = std::make_unique<db::Store>(testing::openStore(path_));
    return *store_;
  }
  const analysis::SessionRecords& records(int units) {
    auto it = records_.find(units);
    if (it == records_.end()) {
      const perf::StoredSession& stored = session(units);
      it = records_
               .emplace(units, perf::orThrow(acq::readSessionRecords(store(), stored.session, stored.bench,
                                                                     devices::sim::onAxisPhotometry),
                                             "read session records"))
               .first;
    }
    return it->second;
  }

 private:
  testing::RunnerTempDir dir_;
  std::filesystem::path path_ = dir_.file("perf-sessions.sqlite");
  std::map<int, perf::StoredSession> sessions_;
  std::unique_ptr<db::Store> store_;
  std::map<int, analysis::SessionRecords> records_;
};

Sessions& sessions() {
  static Sessions s;
  return s;
}

void setCounters(benchmark::State& state, const perf::StoredSession& stored) {
  state.counters["samples"] = static_cast<double>(stored.samples);
  state.counters["positions"] = static_cast<double>(stored.positions);
  state.counters["sequences"] = static_cast<double>(stored.sequences);
  state.counters["samples_per_s"] =
      benchmark::Counter(static_cast<double>(stored.samples), benchmark::Counter::kIsIterationInvariantRate);
}

// The analysis must have done its whole work, not stopped at a NotComputed: every scan fitted,
// Table 2, random error and the calibration present.
bool analysedWhole(benchmark::State& state, const analysis::SessionAnalysis& a,
                   const perf::StoredSession& stored) {
  const bool whole = a.fieldTable && a.calibration && a.centreModels && a.drift && !a.randomErrors.empty() &&
                     a.scurves.size() + a.randomErrors.size() == stored.sequences;
  if (!whole) state.SkipWithError("the analysis of the stored session is incomplete");
  state.counters["not_computed"] = static_cast<double>(a.notComputed.size());
  return whole;
}

void BM_ReadStoredSessionRecords(benchmark::State& state) {
  const perf::StoredSession& stored = sessions().session(static_cast<int>(state.range(0)));
  const db::Store& store = sessions().store();
  for (auto _ : state) {
    auto read =
        acq::readStoredSessionRecords(store, stored.session, stored.bench, devices::sim::onAxisPhotometry);
    if (!read) {
      state.SkipWithError(read.error().describe().c_str());
      break;
    }
    benchmark::DoNotOptimize(read->records.sequences.data());
  }
  setCounters(state, stored);
}
BENCHMARK(BM_ReadStoredSessionRecords)->Arg(1)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_AnalyseSession(benchmark::State& state) {
  const int units = static_cast<int>(state.range(0));
  const perf::StoredSession& stored = sessions().session(units);
  const analysis::SessionRecords& records = sessions().records(units);
  for (auto _ : state) {
    auto analysed = analysis::analyseSession(records);
    if (!analysed) {
      state.SkipWithError(analysed.error().describe().c_str());
      break;
    }
    if (!analysedWhole(state, *analysed, stored)) break;
  }
  setCounters(state, stored);
}
BENCHMARK(BM_AnalyseSession)->Arg(1)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadAndAnalyseSession(benchmark::State& state) {
  const perf::StoredSession& stored = sessions().session(static_cast<int>(state.range(0)));
  const db::Store& store = sessions().store();
  for (auto _ : state) {
    auto records =
        acq::readSessionRecords(store, stored.session, stored.bench, devices::sim::onAxisPhotometry);
    if (!records) {
      state.SkipWithError(records.error().describe().c_str());
      break;
    }
    auto analysed = analysis::analyseSession(*records);
    if (!analysed) {
      state.SkipWithError(analysed.error().describe().c_str());
      break;
    }
    if (!analysedWhole(state, *analysed, stored)) break;
  }
  setCounters(state, stored);
}
BENCHMARK(BM_ReadAndAnalyseSession)->Arg(1)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();

// What `starbench analyse` does since issue 13: a sequence read and analysed at a time.
void BM_StreamAndAnalyseSession(benchmark::State& state) {
  const perf::StoredSession& stored = sessions().session(static_cast<int>(state.range(0)));
  const db::Store& store = sessions().store();
  for (auto _ : state) {
    auto analysed = perf::streamAndAnalyse(store, stored.session, stored.bench);
    if (!analysed) {
      state.SkipWithError(analysed.error().describe().c_str());
      break;
    }
    if (!analysedWhole(state, *analysed, stored)) break;
  }
  setCounters(state, stored);
}
BENCHMARK(BM_StreamAndAnalyseSession)->Arg(1)->Arg(10)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
