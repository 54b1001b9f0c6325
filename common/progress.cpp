#include "common/progress.h"

#include <fstream>
#include <sstream>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace arthro {

double peak_memory_mb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream fields(line.substr(6));
      double kb = 0;
      fields >> kb;
      return kb / 1024.0;
    }
  }
  return 0.0;
}

void reset_peak_memory() {
  std::ofstream clear("/proc/self/clear_refs");
  if (clear) clear << "5";
}

void release_free_memory() {
  // Under AddressSanitizer or ThreadSanitizer the sanitizer owns the heap: glibc's arenas hold
  // nothing to hand back, and trimming them from a worker thread crashed in glibc's mtrim.
#if defined(__GLIBC__) && !defined(__SANITIZE_ADDRESS__) && !defined(__SANITIZE_THREAD__)
  malloc_trim(0);
#endif
}

ScopedStep::ScopedStep(Progress& progress, std::string name)
    : progress_(progress), name_(std::move(name)), start_(std::chrono::steady_clock::now()) {
  reset_peak_memory();
  progress_.notify(Progress::Event::step_begin, name_, 0.0);
}

ScopedStep::~ScopedStep() {
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  progress_.steps_.push_back({name_, seconds, peak_memory_mb()});
  progress_.notify(Progress::Event::step_end, name_, 1.0);
}

void ScopedStep::update(double fraction) { progress_.notify(Progress::Event::step_update, name_, fraction); }

void Progress::warn(const std::string& message) {
  warnings_.push_back(message);
  notify(Event::warning, message, 0.0);
}

void Progress::notify(Event event, const std::string& text, double fraction) {
  if (observer_) observer_(event, text, fraction);
}

}  // namespace arthro
