#pragma once
// SHA-256 (FIPS 180-4) of bytes and files: the content hashes in manifests and caches.
#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace arthro {

/// Incremental SHA-256: feed bytes with `update`, read the digest once with `hex`/`digest`.
class Sha256 {
 public:
  /// `portable`: never the CPU's SHA instructions (for tests comparing the two).
  explicit Sha256(bool portable = false);
  void update(std::string_view bytes);
  /// The 32-byte digest. Finalises: call `update` no more after it.
  std::array<std::uint8_t, 32> digest();
  /// The digest as 64 lowercase hex digits.
  std::string hex();

 private:
  void block(const std::uint8_t* p);
  bool hardware_;  // the x86 SHA extensions process the blocks
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_ = 0;
  bool finished_ = false;
};

/// Hex SHA-256 of `bytes`.
std::string sha256_hex(std::string_view bytes);

/// The same by the portable code alone, and whether this CPU has the SHA instructions `Sha256`
/// uses instead (for tests comparing the two).
std::string sha256_hex_portable(std::string_view bytes);
bool sha256_has_cpu_instructions();

/// Hex SHA-256 of a file's contents; InputError naming the file when it cannot be read.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace arthro
