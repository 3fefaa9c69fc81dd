#pragma once
// A stored session read and analysed one sequence at a time, each scan's points dropped: what
// `starbench analyse` without --store does (bench/src/session_analysis_run.cpp), without the
// program's bench-file parsing.

#include "acquisition/session_records.h"
#include "analysis/session_analysis.h"
#include "devices/sim/sensor_photometry.h"

namespace sb::perf {

inline Result<analysis::SessionAnalysis> streamAndAnalyse(const db::SessionReader& store,
                                                          db::SessionId session,
                                                          const acq::BenchConfig& bench) {
  std::optional<analysis::SessionAnalyser> analyser;
  auto streamed = acq::streamStoredSessionRecords(
      store, session, bench, devices::sim::onAxisPhotometry, {},
      [&](acq::StoredSessionFacts&& facts) -> Status {
        auto created = analysis::SessionAnalyser::create(
            std::move(facts.records), {}, {}, [](const analysis::ScurveScanResult&) -> Status { return {}; });
        if (!created) return tl::unexpected(created.error());
        analyser.emplace(std::move(*created));
        return {};
      },
      [&](analysis::SequenceRecord&& sequence, db::SequenceId) -> Status { return analyser->add(sequence); });
  if (!streamed) return tl::unexpected(streamed.error());
  return analyser->finish();
}

}  // namespace sb::perf
