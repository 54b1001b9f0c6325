// libFuzzer target: a recording folder as `arthro analyze DIR` reads it (read_recording):
// recording.json and the run CSVs it names. The input is recording.json, then the files' bytes,
// separated by NUL bytes; they are written to a scratch folder under the names recording.json
// gives (plain names only, in order: each run's file, then its contacts_file). Only InputError
// may come out.
#include <unistd.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "common/error.h"
#include "pipeline/recording_io.h"

namespace fs = std::filesystem;

namespace {

fs::path scratch_folder() {
  const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
  return base / ("arthro_fuzz_recording_" + std::to_string(::getpid()));
}

bool plain_name(const std::string& name) {
  return !name.empty() && name.size() < 200 && name.find('/') == std::string::npos && name.find('\0') == std::string::npos && name != "." && name != ".." &&
         name != "recording.json";
}

void write(const fs::path& file, const std::string& bytes) { std::ofstream(file, std::ios::binary) << bytes; }

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const fs::path dir = scratch_folder();
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string input(reinterpret_cast<const char*>(data), size);
  std::vector<std::string> parts;
  for (std::size_t start = 0;;) {
    const std::size_t end = input.find('\0', start);
    parts.push_back(input.substr(start, end == std::string::npos ? std::string::npos : end - start));
    if (end == std::string::npos) break;
    start = end + 1;
  }
  write(dir / "recording.json", parts[0]);
  const nlohmann::json j = nlohmann::json::parse(parts[0], nullptr, false);
  std::size_t next = 1;
  if (j.is_object() && j.contains("runs") && j["runs"].is_array())
    for (const auto& run : j["runs"])
      for (const char* key : {"file", "contacts_file"})
        if (run.is_object() && run.contains(key) && run[key].is_string() && plain_name(run[key].get<std::string>()) && next < parts.size())
          write(dir / run[key].get<std::string>(), parts[next++]);
  try {
    (void)arthro::pipeline::read_recording(dir);
  } catch (const arthro::InputError&) {
  }
  return 0;
}
