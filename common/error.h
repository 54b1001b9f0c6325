#pragma once
// The two kinds of failure every stage reports (DESIGN.md, "Errors").
#include <stdexcept>
#include <string>

namespace arthro {

/// Bad input: a file, a config key or a flag. The message names the file, the line, byte or
/// key, and the offending value. The CLI maps it to exit code 2.
class InputError : public std::runtime_error {
 public:
  explicit InputError(const std::string& message) : std::runtime_error(message) {}
  /// "FILE:WHERE: MESSAGE", WHERE being "line 12", "byte 84" or "key radius_mm".
  InputError(const std::string& file, const std::string& where, const std::string& message);
};

/// A stage that could not succeed on valid input (reconstruction failed, repair impossible).
/// The message says why and what to change. The CLI maps it to exit code 1.
class ProcessError : public std::runtime_error {
 public:
  explicit ProcessError(const std::string& message) : std::runtime_error(message) {}
};

}  // namespace arthro
