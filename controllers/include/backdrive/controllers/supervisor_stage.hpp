#pragma once
// The safety supervisor as the real-time loop's safety stage
// (runtime::SafetyStage, include/backdrive/runtime/safety.hpp):
//
//   controllers::SupervisorStage<M> stage(model, supervisor_params(law_name, cfg, model));  // factory.hpp
//   loop.set_safety(&stage);
//
// Each tick the loop runs the law, then apply(in, raw, out): the supervisor's
// checks on the estimated state, the raw hal::Measurement and the law's
// output, replacing `out` by the supervised output (safe mode: damping, then a
// ramp to zero; torques always within the limits). Its transitions come out of
// pop_event() as runtime::SafetyEvent, which the loop logs as BD_EVENT.
// The loop gives no tick counter to the stage: it counts calls, so missed
// ticks are detected from the device timestamp (repeated samples).

#include "backdrive/controllers/safety_supervisor.hpp"
#include "backdrive/runtime/safety.hpp"

namespace backdrive::controllers {

template <RobotModel M>
class SupervisorStage final : public runtime::SafetyStage<M::kDof, M::kTaskDim> {
 public:
  using Base = runtime::SafetyStage<M::kDof, M::kTaskDim>;
  using typename Base::Input;
  using typename Base::Output;
  using typename Base::Raw;
  using Params = SafetyParams<M::kDof, M::kTaskDim>;

  SupervisorStage(const M& model, const Params& params) : sup_(model, params) {}

  void reset() noexcept override {
    first_ = true;
    tick_ = 0;
  }
  void apply(const Input& in, const Raw& raw, Output& out) noexcept override {
    if (first_) {
      sup_.reset(in);
      first_ = false;
    }
    SupervisorInput<M::kDof, M::kTaskDim> s;
    s.control = in;
    fill_from_measurement(s, raw, hal::Status::kOk, tick_++);
    sup_.supervise_output(s, out);
  }
  bool pop_event(runtime::SafetyEvent& e) noexcept override {
    SafetyEvent x;
    if (!sup_.pop_event(x)) return false;
    e.time_s = x.time_s;
    e.fault_bits = x.fault_bits;
    e.entered_safe_mode = x.entered_safe_mode;
    return true;
  }
  SafetySupervisor<M>& supervisor() noexcept { return sup_; }

 private:
  SafetySupervisor<M> sup_;
  bool first_ = true;
  std::uint64_t tick_ = 0;
};

}  // namespace backdrive::controllers
