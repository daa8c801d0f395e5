// Model functions per robot, and the same quantities from orocos-kdl's general
// solvers on the equivalent open chains (kdl_chains.hpp), side by side:
//   model/ROBOT/{forward_kinematics,jacobian,mass_matrix,coriolis,gravity}
//   model/ROBOT/all_separate   the five pure functions one after the other
//   model/ROBOT/all            the same from robots::ModelTerms (one pose), where
//                              the robot has it, else the pure functions
//   kdl/ROBOT/{forward_kinematics,jacobian,mass_matrix,coriolis,gravity,all}
// Every kdl/ benchmark first checks KDL against backdrive over the sample
// configurations and fails (SkipWithError) beyond 1e-9; counter max_abs_diff.
#include "bench_registry.hpp"
#include "kdl_chains.hpp"

#include <functional>

namespace backdrive::bench {
namespace {

constexpr std::size_t kSampleCount = 256;
constexpr double kAgreement = 1e-9;

template <RobotModel M>
void register_model(const RobotEntry& robot, const M& m) {
  auto samples = std::make_shared<Samples<M>>(make_samples(m, kSampleCount));
  if (samples->q.size() < kSampleCount) throw std::runtime_error(std::string("no samples for ") + robot.name);
  const std::string pre = std::string("model/") + robot.name + "/";
  auto reg = [&](const std::string& what, auto body) {
    benchmark::RegisterBenchmark((pre + what).c_str(), [samples, m, body](benchmark::State& st) {
      std::size_t i = 0;
      for (auto _ : st) {
        body(m, samples->q[i], samples->qd[i]);
        i = (i + 1) & (kSampleCount - 1);
      }
    })->Unit(benchmark::kNanosecond);
  };
  using Q = Vector<M::kDof>;
  reg("forward_kinematics", [](const M& mm, const Q& q, const Q&) { benchmark::DoNotOptimize(forward_kinematics(mm, q)); });
  reg("jacobian", [](const M& mm, const Q& q, const Q&) { benchmark::DoNotOptimize(jacobian(mm, q)); });
  reg("mass_matrix", [](const M& mm, const Q& q, const Q&) { benchmark::DoNotOptimize(mass_matrix(mm, q)); });
  reg("coriolis", [](const M& mm, const Q& q, const Q& qd) { benchmark::DoNotOptimize(coriolis(mm, q, qd)); });
  reg("gravity", [](const M& mm, const Q& q, const Q&) { benchmark::DoNotOptimize(gravity(mm, q)); });
  reg("all_separate", [](const M& mm, const Q& q, const Q& qd) {
    benchmark::DoNotOptimize(forward_kinematics(mm, q));
    benchmark::DoNotOptimize(jacobian(mm, q));
    benchmark::DoNotOptimize(mass_matrix(mm, q));
    benchmark::DoNotOptimize(coriolis(mm, q, qd));
    benchmark::DoNotOptimize(gravity(mm, q));
  });
  reg("all", [](const M& mm, const Q& q, const Q& qd) {
    if constexpr (robots::HasModelTerms<M>) {
      benchmark::DoNotOptimize(robots::ModelTerms<M>::compute(mm, q, qd));
    } else {
      benchmark::DoNotOptimize(forward_kinematics(mm, q));
      benchmark::DoNotOptimize(jacobian(mm, q));
      benchmark::DoNotOptimize(mass_matrix(mm, q));
      benchmark::DoNotOptimize(coriolis(mm, q, qd));
      benchmark::DoNotOptimize(gravity(mm, q));
    }
  });

  // KDL, with its solvers and buffers built once (outside the timing).
  const std::string kpre = std::string("kdl/") + robot.name + "/";
  using K = decltype(make_kdl(m));
  auto kreg = [&](const std::string& what, std::function<void(K&, const Q&, const Q&)> body) {
    benchmark::RegisterBenchmark((kpre + what).c_str(), [samples, m, body](benchmark::State& st) {
      K k = make_kdl(m);
      const Disagreement d = disagreement(m, k, samples->q, samples->qd);
      st.counters["max_abs_diff"] = d.max();
      if (!(d.max() <= kAgreement)) {
        st.SkipWithError("KDL and backdrive disagree by more than 1e-9");
        return;
      }
      std::size_t i = 0;
      for (auto _ : st) {
        body(k, samples->q[i], samples->qd[i]);
        i = (i + 1) & (kSampleCount - 1);
      }
    })->Unit(benchmark::kNanosecond);
  };
  kreg("forward_kinematics", [](K& k, const Q& q, const Q&) { benchmark::DoNotOptimize(k.forward_kinematics(q)); });
  kreg("jacobian", [](K& k, const Q& q, const Q&) { benchmark::DoNotOptimize(k.jacobian(q)); });
  kreg("mass_matrix", [](K& k, const Q& q, const Q&) { benchmark::DoNotOptimize(k.mass_matrix(q)); });
  kreg("coriolis", [](K& k, const Q& q, const Q& qd) { benchmark::DoNotOptimize(k.coriolis(q, qd)); });
  kreg("gravity", [](K& k, const Q& q, const Q&) { benchmark::DoNotOptimize(k.gravity(q)); });
  kreg("all", [](K& k, const Q& q, const Q& qd) {
    benchmark::DoNotOptimize(k.forward_kinematics(q));
    benchmark::DoNotOptimize(k.jacobian(q));
    benchmark::DoNotOptimize(k.mass_matrix(q));
    benchmark::DoNotOptimize(k.coriolis(q, qd));
    benchmark::DoNotOptimize(k.gravity(q));
  });
}

const Registrar models([] {
  for_each_robot([](const RobotEntry& robot, const auto& model) { register_model(robot, model); });
});

}  // namespace
}  // namespace backdrive::bench
