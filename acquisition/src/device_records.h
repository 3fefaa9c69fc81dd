#pragma once
// The sensor link's readings as the store's rows, and back: the runner stores them after each
// position and at the session's end, the replay bench plays stored ones back. Not a public
// header.

#include "db/records.h"
#include "devices/clock.h"
#include "devices/sensor_frames.h"
#include "devices/star_sensor_link.h"

namespace sb::acq {

// The link's counters at host time `at`, as the row of the link named "sensor".
db::LinkCountersRecord toRecord(const devices::LinkCounters& counters, devices::Nanos at);
devices::LinkCounters toCounters(const db::LinkCountersRecord& record);

// A clock estimate at host time `at`; a residual that is not finite (too few samples) is stored as 0.
db::ClockEstimateRecord toRecord(const devices::SensorClockEstimate& estimate, devices::Nanos at);

}  // namespace sb::acq
