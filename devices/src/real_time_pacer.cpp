#include "devices/real_time_pacer.h"

namespace sb::devices {

void RealTimePacer::pace() {
  if (!origin_) {
    origin_ = Origin{paced_.now(), wall_.now()};
    return;
  }
  const auto pacedSince = static_cast<double>((paced_.now() - origin_->paced).count());
  wall_.sleepUntil(origin_->wall + Nanos{static_cast<Nanos::rep>(pacedSince / speed_)});
}

}  // namespace sb::devices
