#pragma once
// SHA-256 (FIPS 180-4), for the provenance hashes of the campaign and bench files a session
// was run from. The dependency list has no crypto library and SQLite has no SHA-256 built in.

#include <array>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace sb::db {

class Sha256 {
 public:
  using Digest = std::array<std::uint8_t, 32>;

  Sha256();
  void update(std::span<const std::uint8_t> bytes);
  void update(std::string_view text);
  // Finishes the hash; the object must not be updated afterwards.
  Digest finish();

 private:
  void compress(const std::uint8_t* block);

  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t totalBytes_ = 0;
};

// Lower-case hex of the digest (64 characters).
std::string toHex(const Sha256::Digest& digest);
std::string sha256Hex(std::string_view text);

}  // namespace sb::db
