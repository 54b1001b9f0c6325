// libFuzzer target: the YAML reconstruct config reader.
#include <cstdint>
#include <string>

#include "common/error.h"
#include "pipeline/config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    arthro::mesh::ScanToSurfaceConfig config;
    // Relative near_mesh paths resolve against a folder with no meshes in it.
    arthro::pipeline::load_config_text(text, "fuzz.yaml", "/nonexistent", config);
  } catch (const arthro::InputError&) {
  }
  return 0;
}
