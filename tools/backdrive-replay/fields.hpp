#pragma once
// Every field of the log's message types, by name, for the csv export and the
// plots: visit_fields(msg, v) calls v(name, value) for each scalar (integers,
// doubles, booleans, strings) and v(name, const std::vector<double>&) for each
// array, in the order of the .lcm file (telemetry/lcmtypes/). A field added to
// a .lcm file is added here, once.
#include "replay.hpp"

#include <string>
#include <vector>

namespace backdrive::replay {

template <class V>
void visit_fields(const lcmt::lcmt_measurement& m, V&& v, const std::string& p) {
  v(p + "read_status", m.read_status);
  v(p + "device_time_ns", m.device_time_ns);
  v(p + "joint_position", m.joint_position);
  v(p + "has_joint_velocity", m.has_joint_velocity);
  v(p + "joint_velocity", m.joint_velocity);
  v(p + "motor_torque", m.motor_torque);
  v(p + "has_force", m.has_force);
  v(p + "force_sensor", m.force_sensor);
  v(p + "rotation_world_sensor", m.rotation_world_sensor);
  v(p + "has_handle_position", m.has_handle_position);
  v(p + "handle_position", m.handle_position);
  v(p + "estop_pressed", m.estop_pressed);
}

template <class V>
void visit_fields(const lcmt::lcmt_robot_state& m, V&& v) {
  v("utime", m.utime);
  v("tick", m.tick);
  v("time_s", m.time_s);
  v("period_s", m.period_s);
  v("q", m.q);
  v("qd", m.qd);
  v("tau_commanded", m.tau_commanded);
  v("tau_controller", m.tau_controller);
  v("tau_measured", m.tau_measured);
  v("x", m.x);
  v("xd", m.xd);
  v("force_world", m.force_world);
  v("x_ref", m.x_ref);
  v("xd_ref", m.xd_ref);
  v("stiffness", m.stiffness);
  v("support_force", m.support_force);
  v("passivity_energy_J", m.passivity_energy_J);
  v("added_damping", m.added_damping);
  v("fault_bits", m.fault_bits);
  v("safe_mode", m.safe_mode);
  v("phase", m.phase);
  v("skipped_slots", m.skipped_slots);
  v("previous_overrun", m.previous_overrun);
  v("consecutive_overruns", m.consecutive_overruns);
  v("torque_scale", m.torque_scale);
  visit_fields(m.measurement, v, "measurement.");
}

template <class V>
void visit_fields(const lcmt::lcmt_loop_stats& m, V&& v) {
  v("utime", m.utime);
  v("time_s", m.time_s);
  v("clock_mode", m.clock_mode);
  v("realtime_scheduling", m.realtime_scheduling);
  v("memory_locked", m.memory_locked);
  v("ticks", m.ticks);
  v("missed_ticks", m.missed_ticks);
  v("overruns", m.overruns);
  v("consecutive_overruns", m.consecutive_overruns);
  v("max_consecutive_overruns", m.max_consecutive_overruns);
  v("wakeup_latency_max_us", m.wakeup_latency_max_us);
  v("wakeup_latency_p999_us", m.wakeup_latency_p999_us);
  v("compute_max_us", m.compute_max_us);
  v("compute_p999_us", m.compute_p999_us);
  v("compute_mean_us", m.compute_mean_us);
  v("period_min_us", m.period_min_us);
  v("period_max_us", m.period_max_us);
  v("telemetry_dropped", m.telemetry_dropped);
  v("fault_bits", m.fault_bits);
}

template <class V>
void visit_fields(const lcmt::lcmt_event& m, V&& v) {
  v("utime", m.utime);
  v("time_s", m.time_s);
  v("type", m.type);
  v("name", m.name);
  v("code", m.code);
  v("value", std::vector<double>(std::begin(m.value), std::end(m.value)));
  v("text", m.text);
}

template <class V>
void visit_fields(const lcmt::lcmt_config& m, V&& v) {
  v("utime", m.utime);
  v("version", m.version);
  v("config_file", m.config_file);
  v("config_text", m.config_text);
  v("options_json", m.options_json);
  v("num_files", m.num_files);
  for (std::size_t i = 0; i < m.file_names.size() && i < m.file_texts.size(); ++i) {
    v("file_names[" + std::to_string(i) + "]", m.file_names[i]);
    v("file_texts[" + std::to_string(i) + "]", m.file_texts[i]);
  }
}

}  // namespace backdrive::replay
