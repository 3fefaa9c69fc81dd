#pragma once
// The link counters' one list: each counter of LinkCountersRecord with its column name in the
// store's link_counters table. The writer's insert and binds, the store's reader, the CSV export
// and the live view's JSON are all made from it, so a counter added here is stored, read,
// exported and shown, and no two of them can disagree on which number is which.

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

#include "db/records.h"

namespace sb::db {

struct LinkCounterColumn {
  std::string_view name;  // the column in link_counters, the CSV header, the JSON key
  std::uint64_t LinkCountersRecord::*member;
};

// In the table's column order (db/src/schema.cpp), after host_time_ns and link_name.
inline constexpr auto kLinkCounterColumns = std::to_array<LinkCounterColumn>({
    {"bytes_received", &LinkCountersRecord::bytesReceived},
    {"frames_accepted", &LinkCountersRecord::framesAccepted},
    {"star_lists", &LinkCountersRecord::starLists},
    {"star_windows", &LinkCountersRecord::starWindows},
    {"health_frames", &LinkCountersRecord::healthFrames},
    {"crc_errors", &LinkCountersRecord::crcErrors},
    {"length_over_bound", &LinkCountersRecord::lengthOverBound},
    {"malformed", &LinkCountersRecord::malformed},
    {"unknown_type", &LinkCountersRecord::unknownType},
    {"incomplete_dropped", &LinkCountersRecord::incompleteDropped},
    {"resyncs", &LinkCountersRecord::resyncs},
    {"bytes_discarded", &LinkCountersRecord::bytesDiscarded},
    {"reconnects", &LinkCountersRecord::reconnects},
});

// Every entry names its column and its member (no default-initialised entry slipped in).
constexpr bool everyColumnComplete() {
  for (const LinkCounterColumn& column : kLinkCounterColumns)
    if (column.name.empty() || column.member == nullptr) return false;
  return true;
}
static_assert(everyColumnComplete(), "a link counter column without its name or member");

// Every counter of the record is in the list: the record is its time, its link's name and the
// counters (a counter added to the record and not to the list fails here).
static_assert(sizeof(LinkCountersRecord) == sizeof(std::int64_t) + sizeof(std::string) +
                                                kLinkCounterColumns.size() * sizeof(std::uint64_t),
              "a new link counter: add it to kLinkCounterColumns");

// The counters' column names joined by ", ", each after `prefix`: "t.bytes_received, t.frames_accepted, ...".
inline std::string linkCounterColumnList(std::string_view prefix = {}) {
  std::string out;
  for (const LinkCounterColumn& column : kLinkCounterColumns) {
    if (!out.empty()) out += ", ";
    out += prefix;
    out += column.name;
  }
  return out;
}

}  // namespace sb::db
