// libFuzzer target: every mesh reader arthro implements itself (STL, PLY, OBJ, OFF, VTP). The
// first byte picks the format, the rest is the file.
#include <cstdint>
#include <string>

#include "common/error.h"
#include "mesh/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* kNames[] = {"f.stl", "f.ply", "f.obj", "f.off", "f.vtp"};
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    arthro::mesh::read_mesh_bytes(bytes, kNames[data[0] % 5], arthro::LengthUnit::mm, true);
  } catch (const arthro::InputError&) {
  }
  return 0;
}
