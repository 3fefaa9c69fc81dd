#include "db/sha256.h"

#include <gtest/gtest.h>

#include <string>

namespace sb::db {
namespace {

// FIPS 180-4 examples (NIST "SHA256.pdf", "SHA2_Additional.pdf").
TEST(Sha256, FipsOneBlockMessage) {
  EXPECT_EQ(sha256Hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
}

TEST(Sha256, FipsTwoBlockMessage) {
  EXPECT_EQ(sha256Hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
}

TEST(Sha256, EmptyMessage) {
  EXPECT_EQ(sha256Hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

TEST(Sha256, FipsLongMessage896Bits) {
  EXPECT_EQ(sha256Hex("abcdefghbcdefghicdefghijdefghijkefghijklfghijklmghijklmnhijklmnoijklmnopjklmnopqklmnop"
                      "qrlmnopqrsmnopqrstnopqrstu"),
            "cf5b16a778af8380036ce59e7b0492370b249b11e8f07a51afac45037afee9d1");
}

TEST(Sha256, OneMillionA) {
  EXPECT_EQ(sha256Hex(std::string(1'000'000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Sha256, PiecewiseUpdatesEqualOneShot) {
  // Split points around the 55/56/64-byte padding boundaries, where off-by-ones live.
  std::string text;
  for (int i = 0; i < 300; ++i) text.push_back(static_cast<char>('a' + i % 26));
  for (std::size_t length : {55u, 56u, 63u, 64u, 65u, 119u, 120u, 300u}) {
    const std::string message = text.substr(0, length);
    for (std::size_t split : {0u, 1u, 7u, 55u, 64u}) {
      if (split > length) continue;
      Sha256 hash;
      hash.update(std::string_view(message).substr(0, split));
      hash.update(std::string_view(message).substr(split));
      EXPECT_EQ(toHex(hash.finish()), sha256Hex(message)) << "length " << length << " split " << split;
    }
  }
}

}  // namespace
}  // namespace sb::db
