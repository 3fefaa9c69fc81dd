// A hostile file opened as a session store and read the way `starbench show` and `sessions` read
// it (summary, sequences, samples, events, analysis results, replay), plus integrity_check. Nothing
// may crash, and the file must be left byte for byte as it was, whether it was refused or read.

#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <system_error>
#include <vector>

#include "db/replay.h"
#include "db/store.h"
#include "fuzz_support.h"

namespace {

namespace fs = std::filesystem;

// One directory per process (libFuzzer -jobs/-fork run several), in memory where there is one;
// removed at exit (libFuzzer ends a timed run with exit()).
struct ScratchDirectory {
  fs::path path;
  ScratchDirectory() {
    const fs::path base = fs::exists("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    path = base / ("starbench-fuzz-store-" + std::to_string(getpid()));
    fs::create_directories(path);
  }
  ~ScratchDirectory() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

const fs::path& scratchDirectory() {
  static const ScratchDirectory dir;
  return dir.path;
}

std::vector<char> readAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void readLikeShow(const sb::db::Store& store) {
  (void)store.integrityCheck();
  auto sessions = store.sessions();
  if (!sessions) return;
  int budget = 64;  // rows read per input: a huge store must not make one input slow
  for (const auto& s : *sessions) {
    if (--budget < 0) break;
    (void)store.summary(s.id);
    (void)store.events(s.id);
    (void)store.analysisResults(s.id);
    (void)store.completedPositions(s.id);
    (void)sb::db::replay(store, s.id);
    auto sequences = store.sequences(s.id);
    if (!sequences) continue;
    for (const auto& q : *sequences) {
      for (const auto& p : q.positions) {
        if (--budget < 0) return;
        (void)store.samples(p.position.id);
        (void)store.windows(p.position.id);
      }
    }
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path path = scratchDirectory() / "store.sqlite";
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(path.string() + suffix);
  {
    std::ofstream out(path, std::ios::binary);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  }
  {
    auto store = sb::db::Store::openReadOnly(path);
    if (store)
      readLikeShow(*store);
    else
      FUZZ_CHECK(!store.error().message.empty());
  }
  const std::vector<char> after = readAll(path);
  FUZZ_CHECK(after.size() == size);
  FUZZ_CHECK(size == 0 || std::equal(after.begin(), after.end(), reinterpret_cast<const char*>(data)));
  return 0;
}
