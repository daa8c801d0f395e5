#include "backdrive/runtime/realtime.hpp"

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>

#include <pthread.h>
#include <sched.h>
#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>
#include <time.h>

namespace backdrive::runtime {

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t realtime_offset_ns() noexcept {
  timespec a{};
  timespec r{};
  timespec b{};
  clock_gettime(CLOCK_MONOTONIC, &a);
  clock_gettime(CLOCK_REALTIME, &r);
  clock_gettime(CLOCK_MONOTONIC, &b);
  const std::int64_t mono = (static_cast<std::int64_t>(a.tv_sec) * 1'000'000'000 + a.tv_nsec +
                             static_cast<std::int64_t>(b.tv_sec) * 1'000'000'000 + b.tv_nsec) / 2;
  return static_cast<std::int64_t>(r.tv_sec) * 1'000'000'000 + r.tv_nsec - mono;
}

void sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(deadline_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

std::string RealtimeReport::warning_line() const {
  if (problems.empty()) return {};
  return "backdrive: warning: real-time setup refused (" + problems +
         "); running best effort with default scheduling, latency figures will show it";
}

bool lock_process_memory(std::string* why) {
  if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) return true;
  if (why != nullptr) *why = std::strerror(errno);
  return false;
}

CpuLatencyHold::CpuLatencyHold(int microseconds) noexcept {
  if (microseconds < 0) return;
  const int fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
  if (fd < 0) {
    why_ = std::string("/dev/cpu_dma_latency: ") + std::strerror(errno);
    return;
  }
  const std::int32_t value = microseconds;
  if (::write(fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
    why_ = std::string("/dev/cpu_dma_latency: ") + std::strerror(errno);
    ::close(fd);
    return;
  }
  fd_ = fd;
}

CpuLatencyHold::~CpuLatencyHold() {
  if (fd_ >= 0) ::close(fd_);
}

namespace {
void append(std::string& s, const std::string& what) {
  if (!s.empty()) s += "; ";
  s += what;
}

int pick_cpu(int requested) {
  cpu_set_t set;
  CPU_ZERO(&set);
  if (sched_getaffinity(0, sizeof(set), &set) != 0) return requested < 0 ? 0 : requested;
  if (requested >= 0) return requested;
  int last = 0;
  for (int i = 0; i < CPU_SETSIZE; ++i) {
    if (CPU_ISSET(i, &set)) last = i;
  }
  return last;
}
// The new thread names itself before it runs `fn`, so code in `fn` already sees
// its name (naming it from the parent after pthread_create raced with it).
struct NamedStart {
  void* (*fn)(void*);
  void* arg;
  char name[16];  // the kernel's limit, with the terminating NUL
};

void* named_entry(void* p) {
  NamedStart start = *static_cast<NamedStart*>(p);
  delete static_cast<NamedStart*>(p);
  pthread_setname_np(pthread_self(), start.name);
  return start.fn(start.arg);
}
}  // namespace

std::uint64_t start_thread(const char* name, void* (*user_fn)(void*), void* user_arg,
                           const RealtimeRequest& request, RealtimeReport* report) {
  RealtimeReport local;
  RealtimeReport& rep = report != nullptr ? *report : local;
  rep.requested = request.enable;
  auto start = std::make_unique<NamedStart>();
  start->fn = user_fn;
  start->arg = user_arg;
  std::snprintf(start->name, sizeof(start->name), "%s", name);
  void* (*const fn)(void*) = named_entry;
  void* const arg = start.get();
  pthread_t thread{};
  int rc = -1;
  if (request.enable) {
    pthread_attr_t attr;
    pthread_attr_init(&attr);
    pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
    pthread_attr_setschedpolicy(&attr, SCHED_FIFO);
    sched_param sp{};
    sp.sched_priority = request.priority;
    pthread_attr_setschedparam(&attr, &sp);
    const bool pin = request.cpu != kNoAffinity;
    const int cpu = pin ? pick_cpu(request.cpu) : -1;
    cpu_set_t set;
    CPU_ZERO(&set);
    if (pin) {
      CPU_SET(cpu, &set);
      pthread_attr_setaffinity_np(&attr, sizeof(set), &set);
    }
    rc = pthread_create(&thread, &attr, fn, arg);
    pthread_attr_destroy(&attr);
    if (rc == 0) {
      rep.fifo = true;
      rep.priority = request.priority;
      rep.affinity = pin;
      rep.cpu = cpu;
    } else {
      append(rep.problems, "SCHED_FIFO priority " + std::to_string(request.priority) +
                               (pin ? " on CPU " + std::to_string(cpu) : std::string()) + ": " + std::strerror(rc));
      // Best effort: default scheduling, but still try the affinity alone.
      pthread_attr_t attr2;
      pthread_attr_init(&attr2);
      if (pin) pthread_attr_setaffinity_np(&attr2, sizeof(set), &set);
      rc = pthread_create(&thread, &attr2, fn, arg);
      pthread_attr_destroy(&attr2);
      if (rc == 0) {
        rep.affinity = pin;
        rep.cpu = cpu;
      }
    }
  }
  if (rc != 0) {
    rc = pthread_create(&thread, nullptr, fn, arg);
    if (rc != 0) throw std::runtime_error(std::string("cannot start thread ") + name + ": " + std::strerror(rc));
  }
  start.release();  // the thread owns it now (named_entry deletes it)
  return static_cast<std::uint64_t>(thread);
}

void join_thread(std::uint64_t thread) { pthread_join(static_cast<pthread_t>(thread), nullptr); }

namespace {
sigset_t stop_set() noexcept {
  sigset_t s;
  sigemptyset(&s);
  sigaddset(&s, SIGINT);
  sigaddset(&s, SIGTERM);
  return s;
}
std::atomic<int> g_pending{0};
static_assert(std::atomic<int>::is_always_lock_free);
struct sigaction g_old_int {};
struct sigaction g_old_term {};

extern "C" void on_stop_signal(int signo) {
  int expected = 0;
  g_pending.compare_exchange_strong(expected, signo);
}
}  // namespace

void block_stop_signals() noexcept {
  const sigset_t s = stop_set();
  pthread_sigmask(SIG_BLOCK, &s, nullptr);
}
void unblock_stop_signals() noexcept {
  const sigset_t s = stop_set();
  pthread_sigmask(SIG_UNBLOCK, &s, nullptr);
}

StopSignalLatch::StopSignalLatch() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, &g_old_int);
  sigaction(SIGTERM, &sa, &g_old_term);
}
StopSignalLatch::~StopSignalLatch() {
  sigaction(SIGINT, &g_old_int, nullptr);
  sigaction(SIGTERM, &g_old_term, nullptr);
}
int StopSignalLatch::pending() noexcept { return g_pending.load(std::memory_order_relaxed); }
void StopSignalLatch::clear() noexcept { g_pending.store(0, std::memory_order_relaxed); }

}  // namespace backdrive::runtime
