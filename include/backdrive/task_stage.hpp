#pragma once
// The task stage of the tick (core interface): what the patient is asked to
// do, as the reference the law renders (x₀, ẋ₀ of 000 eq. 3) and the targets
// the task presents. The loop calls reset() on the first tick and update()
// on every tick, between the estimate and the law. RT: noexcept, no allocation.
// Implementations: runtime::HoldTask, runtime::ClockTask (runtime/tasks.hpp).

#include "backdrive/controller.hpp"

#include <cstddef>
#include <cstdint>

namespace backdrive {

/// What a task reports for the log's story of a session: BD_EVENT type "task"
/// (8), code = the kind below, value = its payload, text = "<kind> <detail>".
enum class TaskEventKind : std::int16_t {
  kMoveStart = 1,    // a move is presented           value: target point, from point, move number in the game
  kInitiation = 2,   // the patient initiated it      value: target point, time since presented [s], speed [m/s]
  kReach = 3,        // the hand reached the target   value: target point, time since the wall started [s]
  kTimeout = 4,      // not initiated (value[1] 0) or not reached (value[1] 1) in time; value[0]: target point
  kGameEnd = 5,      // a game (circuit) ended        value: game number, t_m [s] and k [N/m] for the next game
  kSessionEnd = 6,   // the session's games are done  value: games
};

struct TaskEvent {
  TaskEventKind kind = TaskEventKind::kMoveStart;
  double value[3] = {0.0, 0.0, 0.0};
  char text[64] = {};
};

/// A game's result, for telemetry (BD_GAME): what the therapy task measured and
/// chose at the end of a game (analysis::GameResult, in the patient record's terms).
struct GameSummary {
  double time_s = 0.0;
  int game = 0;
  int games = 0;
  int moves = 0;
  double t_m_s = 0.0, k_N_per_m = 0.0;              // in force during the game
  double t_m_after_s = 0.0, k_after_N_per_m = 0.0;  // chosen for the next
  bool updated = false;
  int speed_level = 0, deviation_level = 0;
  double initiation = 0.0, moving = 0.0, aiming = 0.0, reaching = 0.0;  // the display scores, 0..1
};

template <int TaskDim>
struct TaskReference {
  static constexpr int kMaxEvents = 4;
  Vector<TaskDim> x = Vector<TaskDim>::Zero();   // x₀ [m, world]
  Vector<TaskDim> xd = Vector<TaskDim>::Zero();  // ẋ₀ [m/s]
  bool target_changed = false;                    // a new target was presented this tick
  int target_point = 0;                           // its number: P1 the centre, P2.. the targets
  Vector<TaskDim> target = Vector<TaskDim>::Zero();
  MoveGuidance<TaskDim> move{};                   // the move presented (laws that shape their force around it)
  TaskEvent events[kMaxEvents];                   // this tick's task events (published by the tick)
  int num_events = 0;
  bool game_ended = false;                        // a game ended this tick: `game` holds its result
  GameSummary game{};

  /// Adds an event (dropped when kMaxEvents are already there). RT-safe.
  void add_event(TaskEventKind kind, double v0, double v1, double v2, const char* text) noexcept {
    if (num_events >= kMaxEvents) return;
    TaskEvent& e = events[num_events++];
    e.kind = kind;
    e.value[0] = v0;
    e.value[1] = v1;
    e.value[2] = v2;
    std::size_t i = 0;
    for (; text != nullptr && text[i] != '\0' && i + 1 < sizeof e.text; ++i) e.text[i] = text[i];
    e.text[i] = '\0';
  }
};

inline const char* to_string(TaskEventKind kind) noexcept {
  switch (kind) {
    case TaskEventKind::kMoveStart: return "move_start";
    case TaskEventKind::kInitiation: return "initiation";
    case TaskEventKind::kReach: return "reach";
    case TaskEventKind::kTimeout: return "timeout";
    case TaskEventKind::kGameEnd: return "game_end";
    case TaskEventKind::kSessionEnd: return "session_end";
  }
  return "unknown";
}

template <int Dof, int TaskDim>
class TaskStage {
 public:
  using Input = ControlInput<Dof, TaskDim>;
  virtual ~TaskStage() = default;
  /// The first tick of a run (its estimate: the handle's start position).
  virtual void reset(const Input& first) noexcept = 0;
  /// This tick's reference (and target changes) from the estimate.
  virtual void update(const Input& in, TaskReference<TaskDim>& ref) noexcept = 0;
  virtual const char* name() const noexcept = 0;
};

}  // namespace backdrive
