// libFuzzer target: the YAML joint spec reader (with a --set override applied to every input).
#include <cstdint>
#include <string>

#include "common/error.h"
#include "pipeline/joint_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    arthro::pipeline::load_joint_spec_text(text, "fuzz.yaml", "/nonexistent", {"bones.humerus.contact_faces=1000"});
  } catch (const arthro::InputError&) {
  }
  return 0;
}
