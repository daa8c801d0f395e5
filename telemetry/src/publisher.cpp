// The telemetry thread: ring -> lcmt_* messages -> LCM bus and LCM event log.
#include "backdrive/telemetry/publisher.hpp"

#include "backdrive/telemetry/lcm_messages.hpp"

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include <pthread.h>
#include <time.h>

#include <atomic>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

namespace backdrive::telemetry {

const char* to_string(EventType t) noexcept {
  switch (t) {
    case EventType::kStart: return "start";
    case EventType::kStop: return "stop";
    case EventType::kTarget: return "target";
    case EventType::kMode: return "mode";
    case EventType::kFault: return "fault";
    case EventType::kSafeMode: return "safe_mode";
    case EventType::kOverrun: return "overrun";
    case EventType::kTask: return "task";
    case EventType::kCommand: return "command";
  }
  return "unknown";
}

namespace {
template <std::size_t K>
void assign(std::vector<double>& dst, const double (&src)[K], int n) {
  dst.assign(src, src + n);
}
}  // namespace

struct Publisher::Impl {
  PublisherOptions options;
  TelemetryRing ring;
  lcm_t* lcm = nullptr;
  lcm_eventlog_t* log = nullptr;
  bool has_sink() const noexcept { return lcm != nullptr || log != nullptr; }
  std::string ch_state, ch_stats, ch_event, ch_config, ch_game;
  std::thread thread;
  std::atomic<bool> stop{false};
  bool started = false;
  std::atomic<std::uint64_t> published{0};
  std::atomic<std::uint64_t> log_errors{0};
  std::int64_t eventnum = 0;
  std::vector<std::uint8_t> buffer;
  backdrive_lcm::lcmt_robot_state state_msg;
  backdrive_lcm::lcmt_loop_stats stats_msg;
  backdrive_lcm::lcmt_event event_msg;
  backdrive_lcm::lcmt_game game_msg;
  std::uint32_t since_handle = 0;

  explicit Impl(PublisherOptions o) : options(std::move(o)), ring(options.ring_capacity) {
    const std::string& p = options.channel_prefix;
    ch_state = p + "BD_STATE";
    ch_stats = p + "BD_LOOP_STATS";
    ch_event = p + "BD_EVENT";
    ch_config = p + "BD_CONFIG";
    ch_game = p + "BD_GAME";
    if (options.publish_to_bus) {
      lcm = lcm_create(options.lcm_url ? options.lcm_url->c_str() : nullptr);
      if (lcm == nullptr) {
        throw std::runtime_error("cannot create LCM on URL '" +
                                 (options.lcm_url ? *options.lcm_url : std::string("(LCM default)")) + "'");
      }
    }
    if (!options.log_path.empty()) {
      log = lcm_eventlog_create(options.log_path.c_str(), "w");
      if (log == nullptr) {
        if (lcm != nullptr) lcm_destroy(lcm);
        throw std::runtime_error("cannot open LCM log '" + options.log_path + "' for writing: " +
                                 std::strerror(errno));
      }
    }
    buffer.reserve(4096);
  }

  ~Impl() {
    if (log != nullptr) lcm_eventlog_destroy(log);
    if (lcm != nullptr) lcm_destroy(lcm);
  }

  template <class Msg>
  void send(const std::string& channel, std::int64_t utime, const Msg& msg) {
    const int size = msg.getEncodedSize();
    buffer.resize(static_cast<std::size_t>(size));
    msg.encode(buffer.data(), 0, size);
    if (lcm != nullptr) {
      lcm_publish(lcm, channel.c_str(), buffer.data(), static_cast<unsigned int>(size));
      // Let the provider deliver what it queued (memq:// keeps messages until handled).
      if (++since_handle >= 64) {
        since_handle = 0;
        while (lcm_handle_timeout(lcm, 0) > 0) {
        }
      }
    }
    if (log != nullptr) {
      lcm_eventlog_event_t ev{};
      ev.eventnum = eventnum++;
      ev.timestamp = utime;
      ev.channellen = static_cast<std::int32_t>(channel.size());
      ev.datalen = size;
      ev.channel = const_cast<char*>(channel.c_str());
      ev.data = buffer.data();
      if (lcm_eventlog_write_event(log, &ev) != 0) log_errors.fetch_add(1, std::memory_order_relaxed);
    }
    published.fetch_add(1, std::memory_order_relaxed);
  }

  void handle(const Record& r) {
    if (!has_sink()) return;  // no bus, no log: nothing to encode for
    switch (r.kind) {
      case RecordKind::kState: {
        const StateRecord& s = r.state;
        auto& m = state_msg;
        m.utime = r.utime;
        m.tick = s.tick;
        m.time_s = s.time_s;
        m.period_s = s.period_s;
        m.num_joints = s.num_joints;
        m.num_task = s.num_task;
        const int nj = s.num_joints;
        const int nt = s.num_task;
        assign(m.q, s.q, nj);
        assign(m.qd, s.qd, nj);
        assign(m.tau_commanded, s.tau_commanded, nj);
        assign(m.tau_controller, s.tau_controller, nj);
        assign(m.tau_measured, s.tau_measured, nj);
        assign(m.x, s.x, nt);
        assign(m.xd, s.xd, nt);
        assign(m.force_world, s.force_world, nt);
        assign(m.x_ref, s.x_ref, nt);
        assign(m.xd_ref, s.xd_ref, nt);
        assign(m.stiffness, s.stiffness, nt);
        assign(m.support_force, s.support_force, nt);
        m.passivity_energy_J = s.passivity_energy_J;
        m.added_damping = s.added_damping;
        m.fault_bits = static_cast<std::int32_t>(s.fault_bits);
        m.safe_mode = s.safe_mode;
        m.phase = s.phase;
        m.skipped_slots = s.skipped_slots;
        m.previous_overrun = s.previous_overrun;
        m.consecutive_overruns = s.consecutive_overruns;
        m.torque_scale = s.torque_scale;
        auto& raw = m.measurement;
        raw.read_status = s.read_status;
        raw.device_time_ns = s.device_time_ns;
        raw.num_joints = s.num_joints;
        raw.num_task = s.num_task;
        raw.num_rotation = static_cast<std::int16_t>(nt * nt);
        assign(raw.joint_position, s.raw_joint_position, nj);
        raw.has_joint_velocity = s.has_joint_velocity;
        assign(raw.joint_velocity, s.raw_joint_velocity, nj);
        assign(raw.motor_torque, s.raw_motor_torque, nj);
        raw.has_force = s.has_force;
        assign(raw.force_sensor, s.raw_force_sensor, nt);
        assign(raw.rotation_world_sensor, s.raw_rotation_world_sensor, nt * nt);
        raw.has_handle_position = s.has_handle_position;
        assign(raw.handle_position, s.raw_handle_position, nt);
        raw.estop_pressed = s.estop_pressed;
        send(ch_state, r.utime, m);
        break;
      }
      case RecordKind::kStats: {
        const StatsRecord& s = r.stats;
        auto& m = stats_msg;
        m.utime = r.utime;
        m.time_s = s.time_s;
        m.clock_mode = s.clock_mode;
        m.realtime_scheduling = s.realtime_scheduling;
        m.memory_locked = s.memory_locked;
        m.ticks = s.ticks;
        m.missed_ticks = s.missed_ticks;
        m.overruns = s.overruns;
        m.consecutive_overruns = s.consecutive_overruns;
        m.max_consecutive_overruns = s.max_consecutive_overruns;
        m.wakeup_latency_max_us = s.wakeup_latency_max_us;
        m.wakeup_latency_p999_us = s.wakeup_latency_p999_us;
        m.compute_max_us = s.compute_max_us;
        m.compute_p999_us = s.compute_p999_us;
        m.compute_mean_us = s.compute_mean_us;
        m.period_min_us = s.period_min_us;
        m.period_max_us = s.period_max_us;
        m.telemetry_dropped = s.telemetry_dropped;
        m.fault_bits = static_cast<std::int32_t>(s.fault_bits);
        send(ch_stats, r.utime, m);
        break;
      }
      case RecordKind::kEvent: {
        const EventRecord& e = r.event;
        auto& m = event_msg;
        m.utime = r.utime;
        m.time_s = e.time_s;
        m.type = static_cast<std::int16_t>(e.type);
        m.name = to_string(e.type);
        m.code = e.code;
        for (int i = 0; i < 3; ++i) m.value[i] = e.value[i];
        m.text.assign(e.text, strnlen(e.text, sizeof(e.text)));
        send(ch_event, r.utime, m);
        break;
      }
      case RecordKind::kGame: {
        const GameRecord& g = r.game;
        auto& m = game_msg;
        m.utime = r.utime;
        m.time_s = g.time_s;
        m.game = g.game;
        m.games = g.games;
        m.moves = g.moves;
        m.t_m_s = g.t_m_s;
        m.k_N_per_m = g.k_N_per_m;
        m.t_m_after_s = g.t_m_after_s;
        m.k_after_N_per_m = g.k_after_N_per_m;
        m.updated = g.updated;
        m.speed_level = g.speed_level;
        m.deviation_level = g.deviation_level;
        m.initiation = g.initiation;
        m.moving = g.moving;
        m.aiming = g.aiming;
        m.reaching = g.reaching;
        send(ch_game, r.utime, m);
        break;
      }
    }
  }

  std::size_t drain() {
    std::size_t n = 0;
    Record r;
    while (ring.try_pop(r)) {
      handle(r);
      ++n;
    }
    return n;
  }

  void run() {
    while (!stop.load(std::memory_order_acquire)) {
      if (drain() == 0) {
        if (lcm != nullptr) {
          while (lcm_handle_timeout(lcm, 0) > 0) {
          }
        }
        timespec ts{0, 2'000'000};  // 2 ms: idle poll (the ring is 8 s deep at 1 kHz); fewer wake-ups beside the RT thread
        nanosleep(&ts, nullptr);
      }
    }
    drain();
    if (lcm != nullptr) {
      while (lcm_handle_timeout(lcm, 0) > 0) {
      }
    }
  }
};

Publisher::Publisher(PublisherOptions options) : impl_(std::make_unique<Impl>(std::move(options))) {}

Publisher::~Publisher() { stop(); }

TelemetryRing& Publisher::ring() noexcept { return impl_->ring; }

void Publisher::publish_config(const ConfigMessage& config) {
  backdrive_lcm::lcmt_config m;
  m.utime = config.utime;
  m.version = config.version;
  m.config_file = config.config_file;
  m.config_text = config.config_text;
  m.options_json = config.options_json;
  if (config.file_names.size() != config.file_texts.size() || config.file_names.size() > 1000) {
    throw std::invalid_argument("Publisher::publish_config: file_names and file_texts differ in length");
  }
  m.num_files = static_cast<std::int16_t>(config.file_names.size());
  m.file_names = config.file_names;
  m.file_texts = config.file_texts;
  impl_->send(impl_->ch_config, config.utime, m);
}

void Publisher::publish_now(const Record& record) {
  if (impl_->started) throw std::logic_error("Publisher::publish_now while the telemetry thread runs");
  impl_->handle(record);
}

void Publisher::start() {
  if (impl_->started) return;
  impl_->stop.store(false);
  impl_->thread = std::thread([this] {
    pthread_setname_np(pthread_self(), "bd-telemetry");
    impl_->run();
  });
  impl_->started = true;
}

void Publisher::stop() {
  if (!impl_) return;
  if (impl_->started) {
    impl_->stop.store(true, std::memory_order_release);
    impl_->thread.join();
    impl_->started = false;
  } else {
    impl_->drain();
  }
  if (impl_->log != nullptr) {
    lcm_eventlog_destroy(impl_->log);  // flushes and closes
    impl_->log = nullptr;
  }
}

std::string Publisher::channel(const char* base) const { return impl_->options.channel_prefix + base; }

bool Publisher::has_sink() const noexcept { return impl_->has_sink(); }

std::uint64_t Publisher::messages_published() const noexcept {
  return impl_->published.load(std::memory_order_relaxed);
}
std::uint64_t Publisher::log_errors() const noexcept { return impl_->log_errors.load(std::memory_order_relaxed); }

}  // namespace backdrive::telemetry
