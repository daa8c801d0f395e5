#pragma once
// What the real-time thread hands to the telemetry thread: one fixed-size,
// trivially copyable record per item, through a lock-free SPSC ring. A single
// ring for state, statistics and events keeps their order in the log the order
// in which the loop produced them (the log is then deterministic in --fast mode).
// No LCM type appears here: the publisher (src/telemetry/) encodes records.

#include "backdrive/telemetry/spsc_ring.hpp"

#include <cstddef>
#include <cstdint>

namespace backdrive::telemetry {

inline constexpr int kMaxJoints = 8;
inline constexpr int kMaxTask = 6;

enum class RecordKind : std::uint8_t { kState = 0, kStats = 1, kEvent = 2, kGame = 3 };

/// lcmt_event.type
enum class EventType : std::int16_t {
  kStart = 1,
  kStop = 2,
  kTarget = 3,
  kMode = 4,
  kFault = 5,
  kSafeMode = 6,
  kOverrun = 7,
  kTask = 8,  // a task event (code: TaskEventKind, value: its payload; backdrive/task_stage.hpp)
  kCommand = 9,  // an operator's command, taken or refused (code: CommandVerdict, value: command, sequence, size;
                 // backdrive/telemetry/commands.hpp)
};
const char* to_string(EventType t) noexcept;

struct StateRecord {
  std::int64_t tick;
  double time_s;
  double period_s;
  std::int8_t num_joints;
  std::int8_t num_task;
  std::int8_t phase;  // 0 running, 1 ramping down, 2 safe mode (the safety stage's stop sequence)
  bool safe_mode;
  std::uint32_t fault_bits;
  double q[kMaxJoints];
  double qd[kMaxJoints];
  double tau_commanded[kMaxJoints];
  double tau_controller[kMaxJoints];
  double tau_measured[kMaxJoints];
  double x[kMaxTask];
  double xd[kMaxTask];
  double force_world[kMaxTask];
  double x_ref[kMaxTask];
  double xd_ref[kMaxTask];
  double stiffness[kMaxTask];
  double support_force[kMaxTask];
  double passivity_energy_J;
  double added_damping;
  // What the tick was given (TickTiming, TickClock) and the raw measurement
  // (hal::Measurement as read): enough to run the same tick again (backdrive-replay rerun).
  std::int64_t skipped_slots;
  bool previous_overrun;
  std::int32_t consecutive_overruns;
  double torque_scale;
  std::int8_t read_status;  // hal::Status
  bool has_joint_velocity;
  bool has_force;
  bool has_handle_position;
  bool estop_pressed;
  std::int64_t device_time_ns;
  double raw_joint_position[kMaxJoints];
  double raw_joint_velocity[kMaxJoints];
  double raw_motor_torque[kMaxJoints];
  double raw_force_sensor[kMaxTask];
  double raw_rotation_world_sensor[kMaxTask * kMaxTask];  // row-major, num_task × num_task
  double raw_handle_position[kMaxTask];
};

struct StatsRecord {
  double time_s;
  std::int8_t clock_mode;  // 0 real time, 1 fast
  bool realtime_scheduling;
  bool memory_locked;
  std::int64_t ticks;
  std::int64_t missed_ticks;
  std::int64_t overruns;
  std::int32_t consecutive_overruns;
  std::int32_t max_consecutive_overruns;
  double wakeup_latency_max_us;
  double wakeup_latency_p999_us;
  double compute_max_us;
  double compute_p999_us;
  double compute_mean_us;
  double period_min_us;
  double period_max_us;
  std::int64_t telemetry_dropped;
  std::uint32_t fault_bits;
};

struct EventRecord {
  double time_s;
  EventType type;
  std::int32_t code;
  double value[3];
  char text[96];  // NUL-terminated
};

/// A therapy game's result (lcmt_game, BD_GAME).
struct GameRecord {
  double time_s;
  std::int32_t game, games, moves;
  double t_m_s, k_N_per_m, t_m_after_s, k_after_N_per_m;
  bool updated;
  std::int8_t speed_level, deviation_level;
  double initiation, moving, aiming, reaching;
};

struct Record {
  RecordKind kind = RecordKind::kState;
  std::int64_t utime = 0;  // log timestamp, us
  union {
    StateRecord state;
    StatsRecord stats;
    EventRecord event;
    GameRecord game;
  };
  Record() noexcept : state{} {}
};

using TelemetryRing = SpscRing<Record>;

/// Copy a C string into a fixed buffer, truncating, always NUL-terminated. noexcept, no allocation.
inline void copy_text(char (&dst)[96], const char* src) noexcept {
  std::size_t i = 0;
  if (src != nullptr) {
    for (; i + 1 < sizeof(dst) && src[i] != '\0'; ++i) dst[i] = src[i];
  }
  dst[i] = '\0';
}

}  // namespace backdrive::telemetry
