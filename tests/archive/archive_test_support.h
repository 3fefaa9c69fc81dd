#pragma once
// The archive tests' server: the one tests/archive/pg_server.sh started for ctest (the fixture
// archive_pg, its URL in $STARBENCH_PG_DIR/url), or, when the test program runs by itself, one it
// starts for its own run and stops at the end (a GoogleTest environment). Each test gets a fresh
// database of its own on it, so tests are independent and may run in parallel.

#include <gtest/gtest.h>
#include <libpq-fe.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace sb::testing {

// The campaign files the archive tests run, built from their parts so that each test says only
// what is its own: a campaign `name` of `samples` samples a position on the default star, then its
// [[procedure]] tables.
std::string archiveCampaign(const std::string& name, int samples, const std::string& procedures);
// The S-curve "center-x" along the outer axis from 0 deg, `count` steps of `stepDeg`.
std::string centerXScurve(double stepDeg, int count);
// The 3 x 3 "calibration" grid over +-8 deg.
std::string calibrationGrid3x3();

std::filesystem::path archiveSourceDir();

// The server's base URL (database postgres).
const std::string& archiveServerUrl();

// Runs fixed SQL on `url`; returns the first value of the first row ("" if none). Fails the test
// on an error.
std::string pgValue(const std::string& url, const std::string& sql);

// A database of its own for one test, dropped at the end.
class ArchiveDatabase {
 public:
  ArchiveDatabase();
  ~ArchiveDatabase();
  ArchiveDatabase(const ArchiveDatabase&) = delete;
  ArchiveDatabase& operator=(const ArchiveDatabase&) = delete;
  const std::string& url() const { return url_; }
  const std::string& name() const { return name_; }

 private:
  std::string name_;
  std::string url_;
};

}  // namespace sb::testing
