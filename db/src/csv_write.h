#pragma once
// The CSV files of an export (db/csv_export.h), whatever store they come from: the file's export
// and the archive's (archive_export.cpp) write them with these, so that both write the same bytes.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "analysis/result.h"
#include "db/csv_export.h"
#include "db/safe_file.h"

namespace sb::db::csv {

// Creates `directory` if needed; without `overwrite`, a directory that is not empty is refused.
Status prepareDirectory(const std::filesystem::path& directory, const CsvExportOptions& options);

// RFC 4180: a field holding a comma, a quote, CR or LF is quoted and its quotes doubled.
void appendField(std::string& line, std::string_view text);
// The shortest form that reads back to the same double.
void appendReal(std::string& line, double value);
// u16 little endian pixels as space-separated decimal values.
void appendPixels(std::string& line, std::span<const std::uint8_t> bytes);

// One CSV file: lines (without their CRLF) written in pieces of about 64 KiB.
class TableFile {
 public:
  static Result<TableFile> open(const std::filesystem::path& file, const CsvExportOptions& options);
  Status addLine(std::string_view line);
  Status close();

 private:
  explicit TableFile(WriteFile out) : out_(std::move(out)) {}
  Status flush(bool always);
  WriteFile out_;
  std::string pending_;
};

}  // namespace sb::db::csv
