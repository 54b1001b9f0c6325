#pragma once
// How a running command shows its progress on stderr.
#include <atomic>
#include <chrono>
#include <mutex>
#include <string>
#include <thread>

#include "common/progress.h"

namespace arthro::pipeline {

enum class Verbosity { quiet, normal, verbose };

/// Observer for Progress. On a terminal: one status line redrawn every 0.2 s with the step
/// and its elapsed time, for steps that last over a second. Elsewhere (logs, pipes): a plain
/// line when a step has run 10 s, and every 10 s after. Warnings always print unless quiet;
/// step timings print with verbose.
class ProgressDisplay {
 public:
  explicit ProgressDisplay(Verbosity verbosity);
  ~ProgressDisplay();
  ProgressDisplay(const ProgressDisplay&) = delete;
  ProgressDisplay& operator=(const ProgressDisplay&) = delete;

  Progress::Observer observer();
  /// A log line (cleared status line first).
  void info(const std::string& message);

 private:
  void tick();
  void clear_status_locked();

  Verbosity verbosity_;
  bool terminal_;
  std::mutex mutex_;
  std::string step_;
  double fraction_ = 0;
  std::chrono::steady_clock::time_point step_start_;
  std::chrono::steady_clock::time_point last_plain_;
  bool status_shown_ = false;
  std::atomic<bool> stop_{false};
  std::thread ticker_;
};

}  // namespace arthro::pipeline
