#include "common/read_file.h"

#include <atomic>
#include <fstream>
#include <iterator>

#include "common/error.h"

namespace arthro {

namespace {
std::atomic<std::uint64_t> g_input_limit{std::uint64_t{4} << 30};
}  // namespace

std::uint64_t input_limit_bytes() { return g_input_limit.load(); }
void set_input_limit_bytes(std::uint64_t bytes) { g_input_limit.store(bytes); }

void check_input_bytes(std::uint64_t bytes, const std::string& file, const std::string& what) {
  const std::uint64_t limit = input_limit_bytes();
  if (bytes > limit)
    throw InputError(file, "", what + " is " + std::to_string(bytes) + " bytes, over the input limit of " + std::to_string(limit) +
                                   " bytes (--max-input-mb " + std::to_string(limit >> 20) + ")");
}

std::string read_file(const std::filesystem::path& path, const std::string& what) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path.string(), "", "no such " + what);
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (!ec) check_input_bytes(size, path.string(), "the " + what);
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "", "cannot read " + what);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw InputError(path.string(), "", "cannot read " + what);
  return text;
}

}  // namespace arthro
