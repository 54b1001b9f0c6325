#include "common/sha256.h"

#include <gtest/gtest.h>

#include <fstream>

#include "common/error.h"
#include "support/temp_dir.h"

namespace arthro {
namespace {

// FIPS 180-4 / NIST example vectors.
TEST(Sha256, MatchesNistVectors) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// The portable code on its own, whatever the CPU (Sha256 uses the SHA instructions where it can).
TEST(Sha256, PortableCodeMatchesNistVectors) {
  EXPECT_EQ(sha256_hex_portable("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256_hex_portable(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Where the CPU has SHA instructions they process the blocks: they must agree with the portable
// code on every length around the block boundaries and on a long random text. Without them both
// sides would be the portable code, so the comparison is skipped rather than passed.
TEST(Sha256, CpuInstructionsAgreeWithThePortableCode) {
  if (!sha256_has_cpu_instructions()) GTEST_SKIP() << "this CPU has no SHA instructions to compare with the portable code";
  std::string text;
  std::uint32_t x = 12345;
  for (int i = 0; i < 70000; ++i) text += static_cast<char>((x = x * 1664525u + 1013904223u) >> 24);
  for (std::size_t n : {0, 1, 55, 56, 63, 64, 65, 119, 127, 128, 129, 1000, 70000}) {
    const std::string_view part = std::string_view(text).substr(0, n);
    EXPECT_EQ(sha256_hex(part), sha256_hex_portable(part)) << n << " bytes";
  }
}

TEST(Sha256, IncrementalEqualsOneShot) {
  std::string text;
  for (int i = 0; i < 300; ++i) text += static_cast<char>(i * 7);
  Sha256 h;
  for (std::size_t at = 0; at < text.size(); at += 13) h.update(std::string_view(text).substr(at, 13));
  EXPECT_EQ(h.hex(), sha256_hex(text));
}

TEST(Sha256, FileHashEqualsBytesHashAndMissingFileIsInputError) {
  test::TempDir dir;
  const auto path = dir.path() / "x.bin";
  std::ofstream(path, std::ios::binary) << "hello\n";
  EXPECT_EQ(sha256_file(path), sha256_hex("hello\n"));
  EXPECT_THROW(sha256_file(dir.path() / "missing.bin"), InputError);
}

}  // namespace
}  // namespace arthro
