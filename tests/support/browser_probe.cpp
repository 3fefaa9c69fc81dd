#include "support/browser_probe.h"

#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace sb::testing {
namespace {

std::filesystem::path probeScript() {
  const char* dir = std::getenv("STARBENCH_SOURCE_DIR");
  const std::filesystem::path root =
      (dir && *dir) ? std::filesystem::path(dir)
                    : std::filesystem::path(__FILE__).parent_path().parent_path().parent_path();
  return root / "tests" / "support" / "browser_probe.py";
}

std::string readAll(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::vector<std::string> probeArguments(const BrowserProbeRequest& r) {
  std::vector<std::string> args{
      "/usr/bin/python3", probeScript().string(),           "--url",   r.url,
      "--timeout-s",      std::to_string(r.timeoutSeconds), "--width", std::to_string(r.width),
      "--height",         std::to_string(r.height)};
  if (r.waitUntil) args.insert(args.end(), {"--wait-until", *r.waitUntil});
  if (r.sample) {
    args.insert(args.end(), {"--sample", *r.sample, "--samples", std::to_string(r.samples), "--interval-ms",
                             std::to_string(r.sampleIntervalMs)});
  }
  for (const std::string& e : r.evals) args.insert(args.end(), {"--eval", e});
  if (r.screenshotPng) args.insert(args.end(), {"--screenshot", *r.screenshotPng});
  return args;
}

}  // namespace

tl::expected<nlohmann::json, std::string> probeInBrowser(const BrowserProbeRequest& request) {
  // The child's output goes to files, not pipes, so a chatty browser can never block on a full pipe.
  char outTemplate[] = "/tmp/browser-probe-out-XXXXXX";
  char errTemplate[] = "/tmp/browser-probe-err-XXXXXX";
  const int outFd = mkstemp(outTemplate);
  const int errFd = mkstemp(errTemplate);
  if (outFd < 0 || errFd < 0) return tl::unexpected(std::string("browser probe: no temporary file"));
  const std::vector<std::string> args = probeArguments(request);
  const pid_t pid = fork();
  if (pid == 0) {
    dup2(outFd, STDOUT_FILENO);
    dup2(errFd, STDERR_FILENO);
    std::vector<char*> argv;
    for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  close(outFd);
  close(errFd);
  int status = 0;
  if (pid < 0 || waitpid(pid, &status, 0) != pid) status = -1;
  const std::string out = readAll(outTemplate);
  const std::string err = readAll(errTemplate);
  std::filesystem::remove(outTemplate);
  std::filesystem::remove(errTemplate);
  if (status == -1 || !WIFEXITED(status)) return tl::unexpected(std::string("browser probe: did not finish"));
  if (WEXITSTATUS(status) != 0) {
    return tl::unexpected("browser probe (exit " + std::to_string(WEXITSTATUS(status)) + "): " + err);
  }
  nlohmann::json report = nlohmann::json::parse(out, nullptr, false);
  if (report.is_discarded()) return tl::unexpected("browser probe: not JSON: " + out + err);
  return report;
}

std::string fileUrl(const std::string& absolutePath) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string url = "file://";
  for (const unsigned char c : absolutePath) {
    const bool plain = std::isalnum(c) != 0 || c == '/' || c == '-' || c == '_' || c == '.' || c == '~';
    if (plain) {
      url += static_cast<char>(c);
    } else {
      url += '%';
      url += kHex[c >> 4];
      url += kHex[c & 0xF];
    }
  }
  return url;
}

}  // namespace sb::testing
