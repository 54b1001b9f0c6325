#include "support/run_cli.h"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <string>

namespace arthro::test {

CliResult run_arthro(const std::string& binary, const std::string& args) { return run_command(binary + " " + args); }

CliResult run_command(const std::string& command) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return {-1, "popen failed: " + command};
  std::string out;
  std::array<char, 4096> buf;
  while (std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
  const int status = pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

CliResult run_killed_when(const std::string& command, const std::string& ready) {
  return run_command("(" + command + " & pid=$!; for i in $(seq 1200); do if " + ready + "; then break; fi; sleep 0.05; done; kill -9 $pid; wait $pid)");
}

std::string has_lines(const std::string& file, int lines) {
  return "[ -f " + file + " ] && [ $(wc -l < " + file + ") -ge " + std::to_string(lines) + " ]";
}

}  // namespace arthro::test
