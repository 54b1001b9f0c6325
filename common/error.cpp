#include "common/error.h"

namespace arthro {

namespace {
std::string located(const std::string& file, const std::string& where, const std::string& message) {
  std::string out = file;
  if (!where.empty()) out += ":" + where;
  return out + ": " + message;
}
}  // namespace

InputError::InputError(const std::string& file, const std::string& where, const std::string& message)
    : std::runtime_error(located(file, where, message)) {}

}  // namespace arthro
