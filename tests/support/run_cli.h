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

/// `command` started in the background and killed with SIGKILL as soon as the shell test
/// `ready` holds (polled every 50 ms, for at most 60 s), not after a fixed time a faster build
/// would outlive. The result is the killed command's (a nonzero code when the kill landed).
CliResult run_killed_when(const std::string& command, const std::string& ready);

/// A shell test for run_killed_when: `file` exists and has at least `lines` lines.
std::string has_lines(const std::string& file, int lines);

#ifdef ARTHRO_BINARY
/// `arthro ARGS` with the binary of this test target.
inline CliResult arthro(const std::string& args) { return run_arthro(ARTHRO_BINARY, args); }
#endif

}  // namespace arthro::test
