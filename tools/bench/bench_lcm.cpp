// Telemetry encoding and decoding:
//   lcm/state/encode_publish_memq   one BD_STATE encoded and published on memq://
//   lcm/state/encode_log            one BD_STATE encoded and written to an LCM log
//   lcm/state/decode_from_log       a log of 20,000 BD_STATE read back and decoded
//                                   (counter messages_per_s; target >= 1,000,000)
#include "bench_registry.hpp"

#include "backdrive/telemetry/publisher.hpp"

#include "backdrive/telemetry/lcm_messages.hpp"

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wold-style-cast"
#pragma GCC diagnostic ignored "-Wshadow"
#include <lcm/lcm-cpp.hpp>
#pragma GCC diagnostic pop

#include <filesystem>
#include <unistd.h>

namespace backdrive::bench {
namespace {

/// A state record as a 3-joint, 3-axis tick fills it.
telemetry::Record state_record(std::int64_t k) {
  telemetry::Record r;
  r.kind = telemetry::RecordKind::kState;
  r.utime = 1000 * k;
  r.state = telemetry::StateRecord{};
  auto& s = r.state;
  s.tick = k;
  s.time_s = 0.001 * static_cast<double>(k);
  s.period_s = 0.001;
  s.num_joints = 3;
  s.num_task = 3;
  for (int i = 0; i < 3; ++i) {
    const double v = 0.1 * (i + 1) + 1e-6 * static_cast<double>(k);
    s.q[i] = v;
    s.qd[i] = -v;
    s.tau_commanded[i] = s.tau_controller[i] = s.tau_measured[i] = 2.0 * v;
    s.x[i] = s.x_ref[i] = 0.5 * v;
    s.xd[i] = s.xd_ref[i] = 0.1 * v;
    s.force_world[i] = 3.0 * v;
    s.stiffness[i] = 200.0;
    s.support_force[i] = 1.0;
  }
  return r;
}

std::filesystem::path temp_log(const char* what) {
  return std::filesystem::temp_directory_path() /
         (std::string("backdrive-bench-") + what + "-" + std::to_string(::getpid()) + ".lcmlog");
}

void encode_publish_memq(benchmark::State& st) {
  telemetry::PublisherOptions o;
  o.lcm_url = "memq://";
  telemetry::Publisher pub(o);
  std::int64_t k = 0;
  for (auto _ : st) pub.publish_now(state_record(k++));
  st.SetItemsProcessed(st.iterations());
}

void encode_log(benchmark::State& st) {
  const auto path = temp_log("encode");
  {
    telemetry::PublisherOptions o;
    o.publish_to_bus = false;
    o.log_path = path.string();
    telemetry::Publisher pub(o);
    std::int64_t k = 0;
    for (auto _ : st) pub.publish_now(state_record(k++));
    st.SetItemsProcessed(st.iterations());
    if (pub.log_errors() != 0) st.SkipWithError("log write errors");
  }
  std::filesystem::remove(path);
}

void decode_from_log(benchmark::State& st) {
  constexpr std::int64_t kMessages = 20000;
  const auto path = temp_log("decode");
  {
    telemetry::PublisherOptions o;
    o.publish_to_bus = false;
    o.log_path = path.string();
    telemetry::Publisher pub(o);
    for (std::int64_t k = 0; k < kMessages; ++k) pub.publish_now(state_record(k));
  }
  std::int64_t decoded = 0, bad = 0;
  for (auto _ : st) {
    lcm::LogFile f(path.string(), "r");
    backdrive_lcm::lcmt_robot_state m;
    while (const lcm::LogEvent* ev = f.readNextEvent()) {
      if (m.decode(ev->data, 0, ev->datalen) > 0) ++decoded;
      else ++bad;
    }
    benchmark::DoNotOptimize(m);
  }
  std::filesystem::remove(path);
  st.SetItemsProcessed(decoded);
  st.counters["messages_per_s"] = benchmark::Counter(static_cast<double>(decoded), benchmark::Counter::kIsRate);
  if (bad != 0 || decoded != kMessages * static_cast<std::int64_t>(st.iterations())) {
    st.SkipWithError("the log did not decode back to what was written");
  }
}

const Registrar lcm_benches([] {
  benchmark::RegisterBenchmark("lcm/state/encode_publish_memq", encode_publish_memq)->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("lcm/state/encode_log", encode_log)->Unit(benchmark::kNanosecond);
  benchmark::RegisterBenchmark("lcm/state/decode_from_log", decode_from_log)->Unit(benchmark::kMillisecond)->UseRealTime();
});

}  // namespace
}  // namespace backdrive::bench
