# The screw-driven vertical module of MIT-MANUS on its own (000 eq. (4)).
# Joint coordinate: motor angle [rad]; task coordinate: handle height z [m].
robot:
  name: vertical
  type: screw_module
  urdf: vertical.urdf
  screw_module:
    motor_joint: motor
    nut_joint: lift
    lead: 0.019            # m per motor turn (000: "19 mm for every turn of the motor")
    gravity: 9.80665       # m/s², along −z
  actuators:
    peak_torque: 1.5       # N·m (assumed: 3x continuous)
    torque_constant: 0     # N·m/A; not published
  friction:                # at the nut, in N and N·s/m; positions in m of z
    coulomb: 10.0          # 000: "around 10 N of friction"
    viscous: 0.0           # not published
    smoothing_velocity: 0.005   # m/s
    # A measured position dependence (000 eq. (4): F_f(z, ż)) goes here, e.g.
    # coulomb_profile: [[0.0, 11.0], [0.18, 9.5], [0.36, 11.0]]
# Simulated plant, sensors and what holds the handle (--hal sim; docs/sim.md).
# Sensor figures are assumptions (000 does not publish them).
sim:
  seed: 1
  internal_rate_hz: 10000
  current_loop_time_constant_s: 0.0005
  latency_ticks: 1
  initial_handle_position: [0.18]      # middle of the 36 cm travel
  encoder:
    counts_per_rev: [8000]             # motor encoder (assumed): 2.4 µm of height per count
  ft_sensor:
    noise_std_N: 0.1
    bandwidth_hz: 300
    saturation_N: 300
  environment:
    type: none
  faults: []

loop:                                  # the real-time loop (docs/runtime.md)
  rate_hz: 1000
  max_consecutive_overruns: 10         # this many overruns in a row -> safe stop
  ramp_down_s: 0.2                     # torque ramp to zero on a stop
  velocity_cutoff_hz: 50               # encoder velocity: backward difference + 1st-order low-pass
  force_cutoff_hz: 30                  # interaction force: 1st-order low-pass
  realtime: {enable: true, priority: 80, cpu: -1, lock_memory: true}

telemetry:                             # LCM telemetry (docs/telemetry.md)
  channel_prefix: ""
  ring_capacity: 8192

task:                                  # the task layer's reference (docs/runtime.md)
  name: clock                          # clock | hold
  clock:                               # centre: the handle's start position (sim.initial_handle_position)
    radius: 0.1                         # m
    targets: 4
    move_time_s: 1.2                   # minimum-jerk movement time
    dwell_time_s: 1.0
