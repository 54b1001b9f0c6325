// libFuzzer target: the implant parameter file reader, and the family's mesh for every file it
// accepts (coarse, so each input stays fast).
#include <cstdint>
#include <string>

#include "common/error.h"
#include "pipeline/implant_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto params = arthro::pipeline::parse_implant_parameters(text, "fuzz.yaml");
    arthro::mesh::implant::MakeOptions coarse;
    coarse.edge_m = 2e-3;
    arthro::mesh::implant::family(params.family).make(params.values, coarse);
  } catch (const arthro::InputError&) {
  }
  return 0;
}
