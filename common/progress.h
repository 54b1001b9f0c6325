#pragma once
// Progress, timings and counted warnings of a running stage. Passed explicitly to every stage
// (no global logger): the CLI decides how to show it, tests read what was recorded.
#include <chrono>
#include <functional>
#include <string>
#include <vector>

namespace arthro {

/// One finished step: its name, wall time and the peak resident memory reached during it.
struct StepRecord {
  std::string name;
  double seconds = 0.0;
  double peak_memory_mb = 0.0;
};

class Progress;

/// Ends its step when destroyed (RAII), so a step that throws is still closed.
class ScopedStep {
 public:
  ScopedStep(Progress& progress, std::string name);
  ~ScopedStep();
  ScopedStep(const ScopedStep&) = delete;
  ScopedStep& operator=(const ScopedStep&) = delete;
  /// Reports the fraction [0, 1] of this step done.
  void update(double fraction);

 private:
  Progress& progress_;
  std::string name_;
  std::chrono::steady_clock::time_point start_;
};

/// Collects step records and warnings; forwards events to an optional observer (the CLI's
/// display). Warnings are counted, never just printed: callers and tests can fail on them.
class Progress {
 public:
  enum class Event { step_begin, step_update, step_end, warning };
  /// Called with the event, the step name (or warning text) and the fraction done.
  using Observer = std::function<void(Event, const std::string&, double)>;

  Progress() = default;
  explicit Progress(Observer observer) : observer_(std::move(observer)) {}

  /// Starts a named step; keep the returned object alive for the step's duration.
  [[nodiscard]] ScopedStep step(std::string name) { return ScopedStep(*this, std::move(name)); }
  void warn(const std::string& message);

  const std::vector<StepRecord>& steps() const { return steps_; }
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  friend class ScopedStep;
  void notify(Event event, const std::string& text, double fraction);
  std::vector<StepRecord> steps_;
  std::vector<std::string> warnings_;
  Observer observer_;
};

/// Peak resident memory of this process since the last reset, in MB (VmHWM on Linux).
double peak_memory_mb();
/// Resets the peak so the next reading covers only what follows (Linux clear_refs; a no-op
/// elsewhere, where the reading is then the process peak). This also resets what getrusage and
/// GNU time report as the process's maximum RSS: take the largest step's peak instead.
void reset_peak_memory();
/// Hands the allocator's free memory back to the system (glibc's malloc_trim; a no-op
/// elsewhere). After a step frees large buffers, glibc keeps much of that memory resident for
/// reuse, and a next step whose buffers do not fit the freed holes adds its own on top: call
/// it between such steps so the process holds what it uses. Costs a walk of the heap (about a
/// millisecond per 100 MB).
void release_free_memory();

}  // namespace arthro
