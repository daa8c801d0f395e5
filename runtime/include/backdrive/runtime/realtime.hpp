#pragma once
// Operating-system side of the real-time loop (Linux): the monotonic clock,
// absolute sleeps, the real-time thread (SCHED_FIFO, CPU affinity, name),
// mlockall, and the SIGINT/SIGTERM latch. Compiled in src/runtime/realtime.cpp.

#include <cstdint>
#include <string>

namespace backdrive::runtime {

/// CLOCK_MONOTONIC in ns. noexcept, no allocation (vDSO).
std::int64_t monotonic_ns() noexcept;
/// CLOCK_REALTIME − CLOCK_MONOTONIC in ns, sampled now (to stamp logs with wall time).
std::int64_t realtime_offset_ns() noexcept;
/// clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) until `deadline_ns`, resumed on EINTR.
void sleep_until_ns(std::int64_t deadline_ns) noexcept;

/// RealtimeRequest::cpu value: do not pin the thread (the scheduler picks the CPU).
inline constexpr int kNoAffinity = -2;

struct RealtimeRequest {
  bool enable = true;        // ask for SCHED_FIFO / mlockall / affinity at all
  int priority = 80;         // SCHED_FIFO priority 1..99
  int cpu = -1;              // CPU to pin to; -1: the last CPU the process may use; -2: no pinning
  bool lock_memory = true;   // mlockall(MCL_CURRENT | MCL_FUTURE)
  // PM QoS: hold /dev/cpu_dma_latency at this many µs for the run, so idle
  // CPUs stay out of deep C-states (what cyclictest does by default: it writes
  // 0). -1 (the default): leave it alone. Opt in on a dedicated real-time PC:
  // on a VM with haltpoll idle, 0 makes every idle vCPU poll, and on this
  // development VM that brought 0.5 s stalls under load (docs/performance.md).
  int cpu_dma_latency_us = -1;
};

struct RealtimeReport {
  bool requested = false;
  bool fifo = false;         // the thread runs SCHED_FIFO
  int priority = 0;
  bool affinity = false;     // the thread is pinned
  int cpu = -1;
  bool memory_locked = false;
  int cpu_dma_latency_us = -1;  // the PM QoS value held for the run; -1: none
  std::string problems;      // what was refused, "" when all was granted
  /// One line for stderr when something was refused ("" otherwise).
  std::string warning_line() const;
};

/// mlockall(MCL_CURRENT | MCL_FUTURE); false (errno text in *why) when refused.
bool lock_process_memory(std::string* why);

/// Holds a PM QoS CPU latency request (/dev/cpu_dma_latency) while it lives;
/// the kernel drops the request when the file is closed. Not held (held()
/// false, why() says so) when the file cannot be opened or written, e.g.
/// without root: it is 0600.
class CpuLatencyHold {
 public:
  explicit CpuLatencyHold(int microseconds) noexcept;
  ~CpuLatencyHold();
  CpuLatencyHold(const CpuLatencyHold&) = delete;
  CpuLatencyHold& operator=(const CpuLatencyHold&) = delete;
  bool held() const noexcept { return fd_ >= 0; }
  const std::string& why() const noexcept { return why_; }

 private:
  int fd_ = -1;
  std::string why_;
};

/// Start `fn(arg)` on a new thread named `name` (at most 15 characters) with the
/// requested scheduling; falls back to default scheduling (and says so in the
/// report) when SCHED_FIFO or the affinity is refused. Returns the pthread id
/// as an opaque integer; join it with join_thread. Throws std::runtime_error
/// if no thread can be created at all.
std::uint64_t start_thread(const char* name, void* (*fn)(void*), void* arg,
                           const RealtimeRequest& request, RealtimeReport* report);
void join_thread(std::uint64_t thread);

/// Block SIGINT/SIGTERM in the calling thread (threads it starts inherit the mask).
void block_stop_signals() noexcept;
void unblock_stop_signals() noexcept;

/// Install SIGINT/SIGTERM handlers that only latch the signal number (async-signal-safe).
/// The previous handlers are restored by the destructor.
class StopSignalLatch {
 public:
  StopSignalLatch();
  ~StopSignalLatch();
  StopSignalLatch(const StopSignalLatch&) = delete;
  StopSignalLatch& operator=(const StopSignalLatch&) = delete;
  /// 0 while no stop signal arrived, else the first signal number.
  static int pending() noexcept;
  static void clear() noexcept;
};

}  // namespace backdrive::runtime
