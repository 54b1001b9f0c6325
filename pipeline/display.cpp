#include "pipeline/display.h"

#include <unistd.h>

#include <cstdio>

namespace arthro::pipeline {

ProgressDisplay::ProgressDisplay(Verbosity verbosity)
    : verbosity_(verbosity), terminal_(::isatty(STDERR_FILENO) == 1) {
  if (verbosity_ != Verbosity::quiet) ticker_ = std::thread([this] { tick(); });
}

ProgressDisplay::~ProgressDisplay() {
  stop_ = true;
  if (ticker_.joinable()) ticker_.join();
  std::lock_guard lock(mutex_);
  clear_status_locked();
}

void ProgressDisplay::clear_status_locked() {
  if (status_shown_) {
    std::fputs("\r\033[K", stderr);
    status_shown_ = false;
  }
}

void ProgressDisplay::info(const std::string& message) {
  if (verbosity_ == Verbosity::quiet) return;
  std::lock_guard lock(mutex_);
  clear_status_locked();
  std::fprintf(stderr, "arthro: %s\n", message.c_str());
}

Progress::Observer ProgressDisplay::observer() {
  return [this](Progress::Event event, const std::string& text, double fraction) {
    if (verbosity_ == Verbosity::quiet) return;
    std::lock_guard lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    switch (event) {
      case Progress::Event::step_begin:
        step_ = text;
        fraction_ = 0;
        step_start_ = now;
        last_plain_ = now;
        break;
      case Progress::Event::step_update:
        fraction_ = fraction;
        break;
      case Progress::Event::step_end: {
        clear_status_locked();
        if (verbosity_ == Verbosity::verbose)
          std::fprintf(stderr, "arthro: %s done in %.2f s\n", text.c_str(), std::chrono::duration<double>(now - step_start_).count());
        step_.clear();
        break;
      }
      case Progress::Event::warning:
        clear_status_locked();
        std::fprintf(stderr, "arthro: warning: %s\n", text.c_str());
        break;
    }
  };
}

void ProgressDisplay::tick() {
  while (!stop_) {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    std::lock_guard lock(mutex_);
    if (step_.empty()) continue;
    const auto now = std::chrono::steady_clock::now();
    const double elapsed = std::chrono::duration<double>(now - step_start_).count();
    if (terminal_) {
      if (elapsed < 1.0) continue;
      if (fraction_ > 0) std::fprintf(stderr, "\r\033[Karthro: %s %3.0f%% (%.0f s)", step_.c_str(), 100 * fraction_, elapsed);
      else std::fprintf(stderr, "\r\033[Karthro: %s (%.0f s)", step_.c_str(), elapsed);
      status_shown_ = true;
    } else if (std::chrono::duration<double>(now - last_plain_).count() >= 10.0) {
      std::fprintf(stderr, "arthro: %s running for %.0f s\n", step_.c_str(), elapsed);
      last_plain_ = now;
    }
  }
}

}  // namespace arthro::pipeline
