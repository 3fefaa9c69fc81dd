#include "db/session_reader.h"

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

}  // namespace sb::db
