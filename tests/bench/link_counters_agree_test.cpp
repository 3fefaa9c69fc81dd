// The link counters' one list (db/link_counter_columns.h) against a list spelled out here by
// hand: every counter given a distinct value, written by the session writer, read back by the
// store, exported to CSV and shown in the live view's JSON, each compared by its name. A
// swapped column, a counter left out of a writer, reader or export, or a changed column order
// fails here.

#include <gtest/gtest.h>

#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "db/csv_export.h"
#include "db/db_test_support.h"
#include "db/link_counter_columns.h"
#include "db/session_writer.h"
#include "db/store.h"
#include "serve_handler.h"

namespace sb::app::serve {
namespace {

using nlohmann::json;

struct NamedCount {
  std::string name;
  std::uint64_t value;
};

// Distinct counts, none of which is another's bytes shifted: a swap of any two shows.
db::LinkCountersRecord distinctCounters() {
  db::LinkCountersRecord c;
  c.hostTimeNs = 123456789;
  c.linkName = "sensor";
  c.bytesReceived = 1000001;
  c.framesAccepted = 2002;
  c.starLists = 3003;
  c.starWindows = 4004;
  c.healthFrames = 505;
  c.crcErrors = 61;
  c.lengthOverBound = 72;
  c.malformed = 83;
  c.unknownType = 94;
  c.incompleteDropped = 105;
  c.resyncs = 116;
  c.bytesDiscarded = 12127;
  c.reconnects =
      static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());  // the largest storable
  return c;
}

// The columns of docs/store.md's link_counters, in order, with the record's member each holds.
std::vector<NamedCount> byHand(const db::LinkCountersRecord& c) {
  return {{"bytes_received", c.bytesReceived},
          {"frames_accepted", c.framesAccepted},
          {"star_lists", c.starLists},
          {"star_windows", c.starWindows},
          {"health_frames", c.healthFrames},
          {"crc_errors", c.crcErrors},
          {"length_over_bound", c.lengthOverBound},
          {"malformed", c.malformed},
          {"unknown_type", c.unknownType},
          {"incomplete_dropped", c.incompleteDropped},
          {"resyncs", c.resyncs},
          {"bytes_discarded", c.bytesDiscarded},
          {"reconnects", c.reconnects}};
}

std::vector<std::string> splitLine(std::string_view line) {
  std::vector<std::string> fields;
  for (;;) {
    const std::size_t comma = line.find(',');
    fields.emplace_back(line.substr(0, comma));
    if (comma == std::string_view::npos) return fields;
    line.remove_prefix(comma + 1);
  }
}

// The lines of a CSV file without quoted fields, CRLF line ends.
std::vector<std::string> csvLines(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  const std::string text(std::istreambuf_iterator<char>(in), {});
  std::vector<std::string> lines;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = text.find("\r\n", at);
    if (end == std::string::npos) {
      ADD_FAILURE() << file << ": a line without CRLF";
      break;
    }
    lines.push_back(text.substr(at, end - at));
    at = end + 2;
  }
  return lines;
}

TEST(LinkCountersAgree, WriterStoreCsvAndLiveViewNameEveryCounterAlike) {
  db::testing::SessionStoreFixture f;
  const db::LinkCountersRecord counters = distinctCounters();
  const std::vector<NamedCount> expected = byHand(counters);
  ASSERT_EQ(expected.size(), db::kLinkCounterColumns.size());
  {
    auto writer = db::SessionWriter::open(f.path, f.session);
    ASSERT_TRUE(writer) << writer.error().describe();
    db::PositionBatch batch = db::testing::patternBatch(f.sequence, 0, 3);
    batch.linkCounters.push_back(counters);
    ASSERT_TRUE((*writer)->writePosition(std::move(batch)));
    ASSERT_TRUE((*writer)->close());
  }

  auto positions = f.store.positionsSince(f.session, 0, 10);
  ASSERT_TRUE(positions) << positions.error().describe();
  ASSERT_EQ(positions->size(), 1u);
  auto stored = f.store.lastLinkCounters((*positions)[0].position.id);
  ASSERT_TRUE(stored) << stored.error().describe();
  ASSERT_TRUE(stored->has_value());
  EXPECT_EQ(**stored, counters);

  db::testing::TempDir out;
  ASSERT_TRUE(db::exportCsv(f.store, f.session, out.path() / "csv"));
  const std::vector<std::string> lines = csvLines(out.path() / "csv" / "link_counters.csv");
  ASSERT_EQ(lines.size(), 2u);
  std::string header = "id,session_id,position_id,host_time_ns,link_name";
  for (const NamedCount& count : expected) header += "," + count.name;
  EXPECT_EQ(lines[0], header);
  const std::vector<std::string> names = splitLine(lines[0]);
  const std::vector<std::string> values = splitLine(lines[1]);
  ASSERT_EQ(values.size(), names.size());
  std::map<std::string, std::string> row;
  for (std::size_t i = 0; i < names.size(); ++i) row[names[i]] = values[i];
  EXPECT_EQ(row["host_time_ns"], "123456789");
  EXPECT_EQ(row["link_name"], "sensor");
  for (const NamedCount& count : expected)
    EXPECT_EQ(row[count.name], std::to_string(count.value)) << count.name;

  Handler handler(f.store);
  const Response response = handler.handle(
      Request{"GET", "/api/sessions/" + std::to_string(f.session) + "/progress", "127.0.0.1:8080"});
  ASSERT_EQ(response.status, 200) << response.body;
  const json links = json::parse(response.body)["link_counters"];
  ASSERT_EQ(links.size(), 1u);
  const json& link = links[0];
  EXPECT_EQ(link.size(), 2 + expected.size()) << link.dump();
  EXPECT_EQ(link["link"], "sensor");
  EXPECT_EQ(link["host_time_ns"], counters.hostTimeNs);
  for (const NamedCount& count : expected) {
    ASSERT_TRUE(link.contains(count.name)) << count.name;
    EXPECT_EQ(link[count.name].get<std::uint64_t>(), count.value) << count.name;
  }
}

TEST(LinkCountersAgree, ACounterBeyondWhatTheStoreHoldsIsRefusedByName) {
  db::testing::SessionStoreFixture f;
  auto writer = db::SessionWriter::open(f.path, f.session);
  ASSERT_TRUE(writer) << writer.error().describe();
  db::PositionBatch batch = db::testing::patternBatch(f.sequence, 0, 3);
  db::LinkCountersRecord counters = distinctCounters();
  counters.bytesDiscarded = std::uint64_t{1} << 63;
  batch.linkCounters.push_back(counters);
  const auto refused = (*writer)->writePosition(std::move(batch));
  ASSERT_FALSE(refused);
  EXPECT_NE(refused.error().message.find("link counters 0: bytes_discarded beyond 2^63"), std::string::npos)
      << refused.error().message;
  ASSERT_TRUE((*writer)->close());
}

}  // namespace
}  // namespace sb::app::serve
