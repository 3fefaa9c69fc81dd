#pragma once
// Running the starbench program as a separate process from a test: a fresh temporary working
// directory per test, stdout and stderr captured to files, the exit code or the signal returned.

#include <sys/types.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

namespace sb::testing {

// STARBENCH_EXE / STARBENCH_SOURCE_DIR as ctest passes them; empty when not set.
std::string programPath();
std::filesystem::path sourceDir();

struct ProgramResult {
  int exitCode = -1;  // -1 when killed by a signal
  int signal = 0;
  std::string out;
  std::string err;
  std::vector<std::string> outLines() const;
  std::string lastOutLine() const;
};

class Workdir {
 public:
  Workdir();
  ~Workdir();
  Workdir(const Workdir&) = delete;
  Workdir& operator=(const Workdir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path file(const std::string& name) const { return path_ / name; }
  void write(const std::string& name, const std::string& text) const;

 private:
  std::filesystem::path path_;
};

// A started program: poll its stdout, signal it, wait for it.
class Program {
 public:
  // pendingSignals: raised in the child, blocked, before it execs the program, so that they are
  // pending the moment the program starts (a signal "before anything else", deterministically).
  Program(const Workdir& dir, const std::vector<std::string>& args,
          const std::vector<int>& pendingSignals = {});
  pid_t pid() const { return pid_; }
  ~Program();  // kills it if still running
  Program(const Program&) = delete;
  Program& operator=(const Program&) = delete;
  std::string stdoutSoFar() const;
  void signal(int sig) const;
  ProgramResult wait();

 private:
  pid_t pid_ = -1;
  std::filesystem::path out_;
  std::filesystem::path err_;
  bool waited_ = false;
};

ProgramResult runProgram(const Workdir& dir, const std::vector<std::string>& args);

// A file's bytes; empty when it cannot be read.
std::string readFile(const std::filesystem::path& path);
// `text` with the first `from` replaced by `to`; a test failure (and `text` unchanged) when `from`
// is not in it, so that an edited example file cannot silently leave a test on the wrong campaign.
std::string replaceOnce(std::string text, const std::string& from, const std::string& to);
// configs/campaigns/scurve-center-x.toml cut to `positions` positions of five samples, reference
// revisits included, not analysed: a second or so of simulated bench.
std::string shortCenterXCampaign(int positions);

}  // namespace sb::testing
