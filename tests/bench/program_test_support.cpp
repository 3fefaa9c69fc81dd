#include "program_test_support.h"

#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace sb::testing {

std::string programPath() {
  const char* exe = std::getenv("STARBENCH_EXE");
  return exe ? exe : "";
}

std::filesystem::path sourceDir() {
  const char* dir = std::getenv("STARBENCH_SOURCE_DIR");
  if (dir && *dir) return dir;
  // gtest_discover_tests passes only the first entry of a list-valued ENVIRONMENT property, so
  // ctest may set STARBENCH_EXE alone: fall back on where this file is (tests/bench/).
  return std::filesystem::path(__FILE__).parent_path().parent_path().parent_path();
}

namespace {
std::string readAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

std::vector<std::string> ProgramResult::outLines() const {
  std::vector<std::string> lines;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string ProgramResult::lastOutLine() const {
  auto lines = outLines();
  return lines.empty() ? std::string{} : lines.back();
}

Workdir::Workdir() {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("starbench-e2e-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

Workdir::~Workdir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

void Workdir::write(const std::string& name, const std::string& text) const {
  std::ofstream out(path_ / name, std::ios::binary);
  out << text;
}

Program::Program(const Workdir& dir, const std::vector<std::string>& args,
                 const std::vector<int>& pendingSignals) {
  static std::atomic<int> counter{0};
  const int n = counter++;
  out_ = dir.file("stdout-" + std::to_string(n) + ".txt");
  err_ = dir.file("stderr-" + std::to_string(n) + ".txt");
  const std::string exe = programPath();
  if (exe.empty()) throw std::runtime_error("STARBENCH_EXE is not set (run the tests through ctest)");
  std::vector<std::string> argv{exe};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cargv;
  for (auto& a : argv) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  const std::string wd = dir.path().string();
  const std::string outPath = out_.string();
  const std::string errPath = err_.string();
  pid_ = ::fork();
  if (pid_ < 0) throw std::runtime_error("fork failed");
  if (pid_ == 0) {
    const int o = ::open(outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int e = ::open(errPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int in = ::open("/dev/null", O_RDONLY);
    if (o < 0 || e < 0 || in < 0 || ::chdir(wd.c_str()) != 0) ::_exit(127);
    ::dup2(in, 0);
    ::dup2(o, 1);
    ::dup2(e, 2);
    if (!pendingSignals.empty()) {
      sigset_t blocked;
      sigemptyset(&blocked);
      for (int sig : pendingSignals) sigaddset(&blocked, sig);
      ::sigprocmask(SIG_BLOCK, &blocked, nullptr);  // kept across exec, as pending signals are
      for (int sig : pendingSignals) ::raise(sig);
    }
    ::execv(cargv[0], cargv.data());
    ::_exit(127);
  }
}

Program::~Program() {
  if (!waited_ && pid_ > 0) {
    ::kill(pid_, SIGKILL);
    int status = 0;
    ::waitpid(pid_, &status, 0);
  }
}

std::string Program::stdoutSoFar() const {
  return readAll(out_);
}

void Program::signal(int sig) const {
  ::kill(pid_, sig);
}

ProgramResult Program::wait() {
  ProgramResult r;
  int status = 0;
  ::waitpid(pid_, &status, 0);
  waited_ = true;
  if (WIFEXITED(status)) r.exitCode = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.out = readAll(out_);
  r.err = readAll(err_);
  return r;
}

ProgramResult runProgram(const Workdir& dir, const std::vector<std::string>& args) {
  Program p(dir, args);
  return p.wait();
}

std::string readFile(const std::filesystem::path& path) {
  return readAll(path);
}

std::string replaceOnce(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << "'" << from << "' not in the campaign";
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string shortCenterXCampaign(int positions) {
  std::string text = readFile(sourceDir() / "configs" / "campaigns" / "scurve-center-x.toml");
  text = replaceOnce(text, "count = 150", "count = " + std::to_string(positions));
  text = replaceOnce(text, "samples = 20\nrequire", "samples = 5\nrequire");
  text = replaceOnce(text, "hold_deg = 0.0\nsamples = 20", "hold_deg = 0.0\nsamples = 5\nanalyse = false");
  return text;
}

}  // namespace sb::testing
