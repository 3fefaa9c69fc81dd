#include "device_records.h"

#include <cmath>
#include <cstdint>

#include "db/link_counter_columns.h"

namespace sb::acq {

namespace {

// A counter the link gains must be stored and played back too: copyCounts is where, and the
// record's counters are db::kLinkCounterColumns (which checks that the record has no others).
static_assert(sizeof(devices::LinkCounters) == db::kLinkCounterColumns.size() * sizeof(std::uint64_t),
              "a new link counter: add it to copyCounts, db::LinkCountersRecord and db::kLinkCounterColumns");

// The link's counters and their row name them alike: one list serves both directions.
template <class From, class To>
void copyCounts(const From& from, To& to) {
  to.bytesReceived = from.bytesReceived;
  to.framesAccepted = from.framesAccepted;
  to.starLists = from.starLists;
  to.starWindows = from.starWindows;
  to.healthFrames = from.healthFrames;
  to.crcErrors = from.crcErrors;
  to.lengthOverBound = from.lengthOverBound;
  to.malformed = from.malformed;
  to.unknownType = from.unknownType;
  to.incompleteDropped = from.incompleteDropped;
  to.resyncs = from.resyncs;
  to.bytesDiscarded = from.bytesDiscarded;
  to.reconnects = from.reconnects;
}

}  // namespace

db::LinkCountersRecord toRecord(const devices::LinkCounters& counters, devices::Nanos at) {
  db::LinkCountersRecord r;
  r.hostTimeNs = at.count();
  r.linkName = "sensor";
  copyCounts(counters, r);
  return r;
}

devices::LinkCounters toCounters(const db::LinkCountersRecord& record) {
  devices::LinkCounters c;
  copyCounts(record, c);
  return c;
}

db::ClockEstimateRecord toRecord(const devices::SensorClockEstimate& estimate, devices::Nanos at) {
  db::ClockEstimateRecord r;
  r.hostTimeNs = at.count();
  r.offsetNs = estimate.offsetNs;
  r.driftPpm = estimate.driftPpm;
  r.samples = estimate.samples;
  r.residualStdNs = std::isfinite(estimate.residualStdNs) ? estimate.residualStdNs : 0.0;
  r.valid = estimate.valid;
  return r;
}

}  // namespace sb::acq
