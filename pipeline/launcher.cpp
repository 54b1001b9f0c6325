// `arthro`: runs arthro-core (the program, in the same folder) with glibc's allocator told to back
// its large blocks with transparent huge pages (the glibc.malloc.hugetlb=1 tunable: glibc 2.35 or
// later, Linux with THP in "madvise" or "always" mode; elsewhere it does nothing). On a
// million-triangle repair a third of the time went to the kernel filling 4 KiB pages
// (docs/benchmarks.md, "Repair against admesh"). A tunable is read only when a program starts,
// hence this launcher: it links nothing but the C library, so it adds about a millisecond, and
// exec keeps the process — the same pid, signals, exit status and standard streams.
//
// A GLIBC_TUNABLES that already sets glibc.malloc.hugetlb is left as it is
// (GLIBC_TUNABLES=glibc.malloc.hugetlb=0 turns huge pages off). ARTHRO_LAUNCHER is set to this
// program's path, so arthro-core can name it where it writes commands that run arthro again (the
// Slurm scripts).
#include <unistd.h>

#include <cerrno>
#include <climits>
#include <cstdio>
#include <cstdlib>
#include <cstring>

int main(int argc, char** argv) {
  (void)argc;
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) {
    std::fprintf(stderr, "arthro: cannot find its own path (/proc/self/exe): %s\n", std::strerror(errno));
    return 1;
  }
  self[n] = '\0';
  char core[PATH_MAX + 16];
  const int folder = static_cast<int>(std::strrchr(self, '/') - self + 1);
  std::snprintf(core, sizeof core, "%.*sarthro-core", folder, self);

  const char* tunables = std::getenv("GLIBC_TUNABLES");
  if (tunables == nullptr || std::strstr(tunables, "glibc.malloc.hugetlb") == nullptr) {
    static char set[8192];
    const bool others = tunables != nullptr && *tunables != '\0';
    const int length = std::snprintf(set, sizeof set, "%s%sglibc.malloc.hugetlb=1", others ? tunables : "", others ? ":" : "");
    if (length > 0 && static_cast<std::size_t>(length) < sizeof set) setenv("GLIBC_TUNABLES", set, 1);
  }
  setenv("ARTHRO_LAUNCHER", self, 1);
  execv(core, argv);
  std::fprintf(stderr, "arthro: cannot run %s: %s\n", core, std::strerror(errno));
  return 1;
}
