#include "archive_test_support.h"

#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <random>
#include <sstream>

namespace sb::testing {
namespace {

std::string readUrl(const std::filesystem::path& dir) {
  std::ifstream in(dir / "url");
  std::string url;
  std::getline(in, url);
  return url;
}

// A server this test program started itself (no ctest fixture): stopped when the program ends.
class OwnServer : public ::testing::Environment {
 public:
  void SetUp() override {}
  void TearDown() override {
    if (!dir_.empty()) {
      const std::string stop =
          "bash '" + (archiveSourceDir() / "pg_server.sh").string() + "' stop '" + dir_ + "'";
      (void)!std::system(stop.c_str());
    }
  }
  const std::string& url() {
    if (url_.empty()) {
      char pattern[] = "/tmp/starbench-archive-test-XXXXXX";
      dir_ = mkdtemp(pattern);
      const std::string start =
          "bash '" + (archiveSourceDir() / "pg_server.sh").string() + "' start '" + dir_ + "/server'";
      if (std::system(start.c_str()) != 0) throw std::runtime_error("pg_server.sh start failed");
      dir_ += "/server";
      url_ = readUrl(dir_);
    }
    return url_;
  }

 private:
  std::string dir_;
  std::string url_;
};

OwnServer* ownServer() {
  // Registered once; GoogleTest owns and deletes it.
  static OwnServer* server = static_cast<OwnServer*>(::testing::AddGlobalTestEnvironment(new OwnServer));
  return server;
}

}  // namespace

std::string archiveCampaign(const std::string& name, int samples, const std::string& procedures) {
  return fmt::format(R"toml(
[campaign]
name = "{}"
operator = "test"

[star]
magnitude = 4.0
band_nm = [560, 820]

[sampling]
samples = {}
{})toml",
                     name, samples, procedures);
}

std::string centerXScurve(double stepDeg, int count) {
  return fmt::format(R"toml(
[[procedure]]
type = "scurve"
name = "center-x"
axis = "outer"
start_deg = 0.0
step_deg = {}
count = {}
)toml",
                     stepDeg, count);
}

std::string calibrationGrid3x3() {
  return R"toml(
[[procedure]]
type = "grid"
name = "calibration"
outer_min_deg = -8.0
outer_max_deg = 8.0
outer_step_deg = 8.0
inner_min_deg = -8.0
inner_max_deg = 8.0
inner_step_deg = 8.0
)toml";
}

std::filesystem::path archiveSourceDir() {
  const char* sourceDir = std::getenv("STARBENCH_SOURCE_DIR");
  return sourceDir && *sourceDir ? std::filesystem::path(sourceDir) / "tests" / "archive"
                                 : std::filesystem::path(__FILE__).parent_path();
}

const std::string& archiveServerUrl() {
  static const std::string url = [] {
    const char* dir = std::getenv("STARBENCH_PG_DIR");
    if (dir != nullptr && *dir != '\0' && std::filesystem::exists(std::filesystem::path(dir) / "url")) {
      return readUrl(dir);
    }
    return ownServer()->url();
  }();
  return url;
}

std::string pgValue(const std::string& url, const std::string& sql) {
  PGconn* c = PQconnectdb(url.c_str());
  std::string value;
  if (PQstatus(c) != CONNECTION_OK) {
    ADD_FAILURE() << "cannot connect to " << url << ": " << PQerrorMessage(c);
  } else {
    PGresult* r = PQexec(c, sql.c_str());
    const ExecStatusType status = PQresultStatus(r);
    if (status != PGRES_TUPLES_OK && status != PGRES_COMMAND_OK) {
      ADD_FAILURE() << sql << ": " << PQerrorMessage(c);
    } else if (status == PGRES_TUPLES_OK && PQntuples(r) > 0) {
      value = PQgetvalue(r, 0, 0);
    }
    PQclear(r);
  }
  PQfinish(c);
  return value;
}

ArchiveDatabase::ArchiveDatabase() {
  std::random_device random;
  name_ = "t_" + std::to_string(getpid()) + "_" + std::to_string(random() % 1000000);
  pgValue(archiveServerUrl(), "CREATE DATABASE " + name_);
  url_ = archiveServerUrl();
  const std::size_t at = url_.find(":///postgres");
  url_.replace(at, 12, ":///" + name_);
}

ArchiveDatabase::~ArchiveDatabase() {
  pgValue(archiveServerUrl(), "DROP DATABASE IF EXISTS " + name_ + " WITH (FORCE)");
}

}  // namespace sb::testing
