// Writing without following links: a link, a FIFO or a hard link planted where the program writes
// is refused and its target left as it was.

#include "db/safe_file.h"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "db/db_test_support.h"

namespace sb::db {
namespace {

std::string contents(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

TEST(WriteFile, CreatesReplacesAndAppends) {
  testing::TempDir dir;
  const auto path = dir.file("out.txt");
  {
    auto file = WriteFile::open(path, WriteMode::CreateNew);
    ASSERT_TRUE(file) << file.error().message;
    ASSERT_TRUE(file->write("first\n"));
    ASSERT_TRUE(file->close());
  }
  EXPECT_EQ(contents(path), "first\n");
  {
    auto again = WriteFile::open(path, WriteMode::CreateNew);
    ASSERT_FALSE(again);
    EXPECT_EQ(again.error().code, Errc::Io);
    EXPECT_NE(again.error().message.find("already exists"), std::string::npos);
  }
  EXPECT_EQ(contents(path), "first\n");
  {
    auto file = WriteFile::open(path, WriteMode::Append);
    ASSERT_TRUE(file);
    ASSERT_TRUE(file->write("second\n"));
  }
  EXPECT_EQ(contents(path), "first\nsecond\n");
  {
    auto file = WriteFile::open(path, WriteMode::Replace);
    ASSERT_TRUE(file);
    ASSERT_TRUE(file->write("new\n"));
  }
  EXPECT_EQ(contents(path), "new\n");
}

TEST(WriteFile, SymbolicLinkIsRefusedInEveryModeAndItsTargetKept) {
  testing::TempDir dir;
  const auto target = dir.file("precious.txt");
  writeText(target, "precious\n");
  const auto link = dir.file("out.txt");
  std::filesystem::create_symlink(target, link);
  for (const WriteMode mode : {WriteMode::CreateNew, WriteMode::Replace, WriteMode::Append}) {
    auto file = WriteFile::open(link, mode);
    ASSERT_FALSE(file);
    EXPECT_EQ(file.error().code, mode == WriteMode::CreateNew ? Errc::Io : Errc::Permission);
  }
  auto file = WriteFile::open(link, WriteMode::Append);
  ASSERT_FALSE(file);
  EXPECT_NE(file.error().message.find("is a symbolic link"), std::string::npos) << file.error().message;
  EXPECT_EQ(contents(target), "precious\n");
  // A dangling link is not created through either.
  const auto dangling = dir.file("dangling.txt");
  std::filesystem::create_symlink(dir.file("nowhere.txt"), dangling);
  EXPECT_FALSE(WriteFile::open(dangling, WriteMode::Replace));
  EXPECT_FALSE(std::filesystem::exists(dir.file("nowhere.txt")));
}

TEST(WriteFile, HardLinkAndFifoAreRefusedUntouched) {
  testing::TempDir dir;
  const auto target = dir.file("precious.txt");
  writeText(target, "precious\n");
  const auto hard = dir.file("hard.txt");
  std::filesystem::create_hard_link(target, hard);
  auto file = WriteFile::open(hard, WriteMode::Replace);
  ASSERT_FALSE(file);
  EXPECT_EQ(file.error().code, Errc::Permission);
  EXPECT_NE(file.error().message.find("2 hard links"), std::string::npos) << file.error().message;
  EXPECT_EQ(contents(target), "precious\n");  // not truncated before the check

  const auto fifo = dir.file("fifo");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  // No reader: must fail at once rather than wait for one.
  EXPECT_FALSE(WriteFile::open(fifo, WriteMode::Append));
}

}  // namespace
}  // namespace sb::db
