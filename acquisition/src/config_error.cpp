#include "acquisition/config_error.h"

#include <algorithm>

namespace sb::acq {

std::string ConfigIssue::describe() const {
  std::string text = file;
  if (line > 0) text.append(":").append(std::to_string(line));  // not ":" + (GCC 12 -Wrestrict at -O3)
  text += ": ";
  text += message;
  return text;
}

void ConfigIssues::add(int line, int column, std::string key, std::string message) {
  issues_.push_back(ConfigIssue{file_, line, column, std::move(key), std::move(message)});
}

Error ConfigIssues::toError() const {
  // File order, whatever order the checks ran in; stable so that issues on one line keep theirs.
  std::vector<ConfigIssue> sorted = issues_;
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const ConfigIssue& a, const ConfigIssue& b) { return a.line < b.line; });
  std::string message;
  for (const auto& issue : sorted) {
    if (!message.empty()) message += '\n';
    message += issue.describe();
  }
  if (message.empty()) message = file_ + ": invalid configuration";
  return Error{Errc::Config, std::move(message), 0};
}

}  // namespace sb::acq
