#include "devices/real_time_pacer.h"

namespace sb::devices {

void RealTimePacer::pace() {
  if (!origin_) {
    origin_ = Origin{paced_.now(), wall_.now()};
    return;
  }
  wall_.sleepUntil(origin_->wall + (paced_.now() - origin_->paced));
}

}  // namespace sb::devices
