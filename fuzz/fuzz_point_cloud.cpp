// libFuzzer target: every point-cloud reader. The first byte picks the format, the rest is the
// file. Readers may only answer with a cloud or an InputError; anything else is a finding.
#include <cstdint>
#include <string>

#include "common/error.h"
#include "mesh/point_cloud_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* kNames[] = {"f.xyz", "f.ply", "f.pcd", "f.off", "f.igs"};
  const std::string bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  try {
    arthro::Progress progress;
    arthro::mesh::read_point_cloud_bytes(bytes, kNames[data[0] % 5], arthro::LengthUnit::mm, progress);
  } catch (const arthro::InputError&) {
  }
  return 0;
}
