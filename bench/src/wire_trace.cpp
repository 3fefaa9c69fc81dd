#include "wire_trace.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

namespace sb::app {

void WireTrace::write(const std::string& line) {
  std::lock_guard lock(mutex_);
  auto current = spdlog::default_logger();
  if (!current) return;
  if (current != logger_) {
    if (logger_) {
      current->info("wire (the trace written before this log took over: {} lines{})", backlog_.size(),
                    backlogDropped_ > 0 ? fmt::format(", {} earlier ones not kept", backlogDropped_) : "");
      for (const auto& earlier : backlog_) current->info("wire {}", earlier);
    }
    backlog_.clear();
    backlogBytes_ = 0;
    backlogDropped_ = 0;
    logger_ = current;
  }
  current->info("wire {}", line);
  backlog_.push_back(line);
  backlogBytes_ += line.size();
  while (backlogBytes_ > kMaxBacklogBytes && !backlog_.empty()) {
    backlogBytes_ -= backlog_.front().size();
    backlog_.pop_front();
    ++backlogDropped_;
  }
}

}  // namespace sb::app
