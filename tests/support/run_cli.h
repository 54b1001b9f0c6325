#pragma once
// Runs the built arthro executable as a script would, for the CLI tests.
#include <string>

namespace arthro::test {

struct CliResult {
  int code;         ///< exit code (-1 when it did not exit normally)
  std::string out;  ///< stdout and stderr together
};

/// `arthro ARGS` through the shell (quote arguments with ; or spaces), binary given by the
/// ARTHRO_BINARY compile definition of the test target.
CliResult run_arthro(const std::string& binary, const std::string& args);

/// Any shell command line (other programs the tests check outputs with), stdout and stderr
/// together.
CliResult run_command(const std::string& command);

#ifdef ARTHRO_BINARY
/// `arthro ARGS` with the binary of this test target.
inline CliResult arthro(const std::string& args) { return run_arthro(ARTHRO_BINARY, args); }
#endif

}  // namespace arthro::test
