#pragma once
// Hashing coordinates for the hash maps of mesh/ (corner merging, face matching). Private.
#include <cstdint>
#include <cstring>

namespace arthro::mesh::internal {

/// Mixes the bits of `x` into the running hash `h` (splitmix64 finaliser): -0.0 and 0.0 differ,
/// so callers normalise signed zeros first when they must be equal.
inline std::uint64_t hash_mix(std::uint64_t h, double x) {
  std::uint64_t v;
  std::memcpy(&v, &x, 8);
  v ^= h;
  v = (v ^ (v >> 30)) * 0xBF58476D1CE4E5B9ULL;
  v = (v ^ (v >> 27)) * 0x94D049BB133111EBULL;
  return v ^ (v >> 31);
}

/// Seed of a running hash.
constexpr std::uint64_t kHashSeed = 0x9E3779B97F4A7C15ULL;

}  // namespace arthro::mesh::internal
