// Hostile configuration files: what reaches toml++ is bounded (its parser recurses per dotted-key
// part and per nesting level), and echoed input is cut to a readable length.

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "acquisition/bench_config.h"
#include "acquisition/campaign_config.h"

namespace sb::acq {
namespace {

using ::testing::HasSubstr;
using ::testing::Not;

std::string repeat(const std::string& piece, int times) {
  std::string out;
  out.reserve(piece.size() * static_cast<std::size_t>(times));
  for (int i = 0; i < times; ++i) out += piece;
  return out;
}

std::string benchError(const std::string& text) {
  const auto cfg = parseBenchConfig(text, "hostile.toml");
  EXPECT_FALSE(cfg.has_value());
  return cfg ? std::string{} : cfg.error().message;
}

TEST(ConfigBounds, DottedKeyOf35000PartsIsRefusedAtItsLine) {
  const std::string message = benchError("# a hostile file\n\na" + repeat(".a", 35000) + " = 1\n");
  EXPECT_THAT(message, HasSubstr("hostile.toml:3: a dotted key or table header with more than 32 parts"));
  EXPECT_LT(message.size(), 200u);
}

TEST(ConfigBounds, TableHeaderOf35000PartsIsRefused) {
  // Appended, not `"[" + repeat(...)`: GCC 12 at -O3 warns a false -Wrestrict on that.
  const std::string message = benchError(std::string("[").append(repeat("a.", 35000)).append("a]\nx = 1\n"));
  EXPECT_THAT(message, HasSubstr("hostile.toml:1: a dotted key or table header with more than 32 parts"));
  EXPECT_LT(message.size(), 200u);
}

TEST(ConfigBounds, ArrayOfTablesHeaderAndQuotedPartsCountToo) {
  EXPECT_THAT(benchError("[[" + repeat("\"a\".", 40) + "a]]\n"), HasSubstr("more than 32 parts"));
  EXPECT_THAT(benchError("x = {" + repeat("'b' . ", 40) + "c = 1}\n"), HasSubstr("more than 32 parts"));
}

TEST(ConfigBounds, NestedArraysAndInlineTablesAreRefused) {
  EXPECT_THAT(benchError("x = " + repeat("[", 35000) + repeat("]", 35000) + "\n"),
              HasSubstr("hostile.toml:1: arrays and inline tables nested more than 32 deep"));
  EXPECT_THAT(benchError("x = " + repeat("{a = ", 35000) + "1" + repeat("}", 35000) + "\n"),
              HasSubstr("hostile.toml:1: arrays and inline tables nested more than 32 deep"));
  // Across lines, the line where the bound is crossed.
  EXPECT_THAT(benchError("\nx = [\n" + repeat("[\n", 40)), HasSubstr("hostile.toml:34: arrays and inline"));
}

TEST(ConfigBounds, FileOverOneMebibyteIsRefusedBeforeParsing) {
  const std::string text = repeat("# padding padding padding padding\n", 40000);  // 1.36 MB
  const std::string message = benchError(text);
  EXPECT_THAT(message,
              HasSubstr("hostile.toml:30841: the file goes on past 1048576 bytes (1 MiB) here; it is "
                        "1360000 bytes"));
}

TEST(ConfigBounds, MegabyteKeyIsRefusedAndEchoedShort) {
  const std::string message = benchError(repeat("k", 1000000) + " = 1\n");
  EXPECT_THAT(message,
              HasSubstr("hostile.toml:1: a key of 1000000 bytes, longer than the 256 bytes allowed: " +
                        repeat("k", 60) + "..."));
  EXPECT_LT(message.size(), 200u);
  const std::string quoted = benchError("[sensor]\n\"" + repeat("q", 1000000) + "\" = 1\n");
  EXPECT_THAT(quoted, HasSubstr("hostile.toml:2: a key of 1000000 bytes"));
  EXPECT_LT(quoted.size(), 200u);
}

TEST(ConfigBounds, LongValuesAndUnknownKeysAreEchoedShort) {
  const std::string value = benchError("[bench]\nclock = \"" + repeat("v", 500000) + "\"\n");
  EXPECT_THAT(value, HasSubstr("hostile.toml:2: bench.clock = \"" + repeat("v", 59) + "... is not one of"));
  EXPECT_LT(value.size(), 300u);
  const std::string key = benchError("[bench]\n" + repeat("u", 250) + " = 1\n");
  EXPECT_THAT(key, HasSubstr("unknown key bench." + repeat("u", 60) + "... (allowed here"));
  EXPECT_LT(key.size(), 300u);
}

TEST(ConfigBounds, CutNeverSplitsAUtf8Character) {
  // "é" is two bytes: after the opening quote, the 60-byte cut falls inside the 30th.
  const std::string message = benchError("[bench]\nclock = \"" + repeat("\xc3\xa9", 61) + "\"\n");
  EXPECT_THAT(message, HasSubstr("clock = \"" + repeat("\xc3\xa9", 29) + "..."));
  EXPECT_THAT(message, Not(HasSubstr("\xc3...")));
}

TEST(ConfigBounds, OrdinaryTextIsNotMistakenForKeysOrNesting) {
  // Dots in numbers and strings, brackets in strings and comments, a long array on one line,
  // multi-line strings holding what would otherwise be keys: all within bounds.
  std::string floats;
  for (int i = 0; i < 200; ++i) floats += (i ? ", " : "") + std::to_string(i) + ".5";
  const std::string text =
      "# [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[ a.b.c.d\n"
      "[campaign]\n"
      "name = \"a.b.c.d.e.f.g.h.i.j.k.l.m.n.o.p.q.r.s.t.u.v.w.x.y.z.a.b.c.d.e.f.g.h [[[[[[[[[[[[[[[[\"\n"
      "notes = '''\n" +
      repeat("a.", 100) + "a = 1\n" + repeat("[", 100) +
      "\n'''\n"
      "operator = \"\"\"x\\\"\"\" [[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[\"\"\"\n"
      "[[procedure]]\n"
      "type = \"scurve_field\"\n"
      "axis = \"outer\"\n"
      "start_deg = -0.03\n"
      "step_deg = 0.0004\n"
      "count = 151\n"
      "field_outer_deg = [" +
      floats + "]\n";
  const auto cfg = parseCampaignConfig(text, "ok.toml", defaultBenchConfig());
  // Refused for its angles (outside the limits), not for its shape.
  ASSERT_FALSE(cfg.has_value());
  EXPECT_THAT(cfg.error().message, Not(HasSubstr("parts")));
  EXPECT_THAT(cfg.error().message, Not(HasSubstr("nested")));
  EXPECT_THAT(cfg.error().message, HasSubstr("field_outer_deg"));
}

TEST(ConfigBounds, CampaignFilesAreBoundedToo) {
  const auto cfg = parseCampaignConfig("[campaign]\nname = \"x\"\n" + repeat("p.", 35000) + "p = 1\n",
                                       "c.toml", defaultBenchConfig());
  ASSERT_FALSE(cfg.has_value());
  EXPECT_THAT(cfg.error().message,
              HasSubstr("c.toml:3: a dotted key or table header with more than 32 parts"));
}

}  // namespace
}  // namespace sb::acq
