// libFuzzer target: the optimize / sensitivity study config reader and the pipeline config
// reader of `arthro run` (the study sections plus scans, stages, export, report).
#include <cstdint>
#include <string>

#include "common/error.h"
#include "pipeline/run_config.h"
#include "pipeline/study_config.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    arthro::pipeline::parse_study_config(text, "fuzz.yaml", "/nonexistent");
  } catch (const arthro::InputError&) {
  }
  try {
    arthro::pipeline::parse_pipeline_config(text, "fuzz.yaml", "/nonexistent");
  } catch (const arthro::InputError&) {
  }
  return 0;
}
