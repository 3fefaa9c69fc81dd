#include "db/session_reader.h"

#include <fmt/format.h>

#include <algorithm>

#include "db/store.h"

namespace sb::db {

Result<std::vector<SequenceSummary>> SessionReader::sequences(SessionId session) const {
  std::vector<SequenceSummary> result;
  auto status = forEachSequence(session, [&](SequenceSummary&& summary) -> Status {
    result.push_back(std::move(summary));
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return result;
}

Result<std::optional<std::int64_t>> SessionReader::firstPositionStartNs(SessionId session) const {
  std::optional<std::int64_t> first;
  auto status = forEachSequence(session, [&](SequenceSummary&& summary) -> Status {
    for (const PositionSummary& p : summary.positions) {
      const std::int64_t start = p.position.record.startedHostNs;
      first = first ? std::min(*first, start) : start;
    }
    return {};
  });
  if (!status) return tl::unexpected(status.error());
  return first;
}

Result<std::vector<StoredEvent>> SessionReader::events(SessionId session) const {
  return fail(Errc::NotFound,
              fmt::format("{}: this source does not offer the events of session {} yet", path(), session));
}

Result<AnalysisRunPoints> SessionReader::analysisRunPoints(AnalysisRunId run) const {
  return fail(Errc::NotFound,
              fmt::format("{}: this source does not offer the points of analysis run {} yet", path(), run));
}

}  // namespace sb::db
