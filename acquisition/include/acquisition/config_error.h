#pragma once
// What is wrong with a configuration file, said the way an editor can jump to it.
//
// A file is read to the end and refused with every issue it has, not only the first, so that one
// round of editing fixes them all. Every issue names the file, the line, the key (dotted path,
// procedures numbered from 1 as in `procedure[2].step_deg`) and what is allowed.

#include <cstddef>
#include <string>
#include <vector>

#include "analysis/result.h"

namespace sb::acq {

struct ConfigIssue {
  std::string file;
  int line = 0;         // 1-based; 0 when the issue concerns the file as a whole
  int column = 0;       // 1-based; 0 when unknown
  std::string key;      // dotted path of the key ("sensor.frame_rate_hz"), empty for the file
  std::string message;  // the whole sentence after "file:line: ", naming the key

  // "campaign.toml:12: procedure[2].step_deg = 0.000001 is below the turntable resolution 0.00001 deg"
  std::string describe() const;
};

class ConfigIssues {
 public:
  explicit ConfigIssues(std::string file) : file_(std::move(file)) {}

  void add(int line, int column, std::string key, std::string message);

  bool empty() const { return issues_.empty(); }
  std::size_t size() const { return issues_.size(); }
  const std::vector<ConfigIssue>& issues() const { return issues_; }
  const std::string& file() const { return file_; }

  // An Errc::Config error listing every issue, one per line, in file order.
  Error toError() const;

 private:
  std::string file_;
  std::vector<ConfigIssue> issues_;
};

}  // namespace sb::acq
