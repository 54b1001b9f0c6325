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
  Sha256();
  void update(std::string_view bytes);
  /// The 32-byte digest. Finalises: call `update` no more after it.
  std::array<std::uint8_t, 32> digest();
  /// The digest as 64 lowercase hex digits.
  std::string hex();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> h_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t length_ = 0;
  bool finished_ = false;
};

/// Hex SHA-256 of `bytes`.
std::string sha256_hex(std::string_view bytes);

/// Hex SHA-256 of a file's contents; InputError naming the file when it cannot be read.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace arthro
