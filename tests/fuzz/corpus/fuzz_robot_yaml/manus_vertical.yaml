# MIT-MANUS carrying the vertical module: the 3-DOF composite (x, y, z).
# q = (shoulder, forearm, screw motor), x = (x, y, z).
robot:
  name: manus_vertical
  type: manus_vertical
  planar: manus.yaml
  vertical: vertical.yaml
  carried_mass: 7.7        # kg, the whole module at the five-bar handle (000: "a mass of 7.7 kg")
# Simulated plant, sensors and what holds the handle (--hal sim; docs/sim.md).
sim:
  seed: 1
  internal_rate_hz: 10000
  current_loop_time_constant_s: 0.0005
  latency_ticks: 1
  initial_handle_position: [0.0, 0.5792, 0.18]
  plant:                               # the plant differs from the controller's model (as a real robot does):
    mass_scale: 1.05                   # 5 % heavier
    friction_scale: 0.8                # less friction than modelled, with a Stribeck peak the model lacks
    stribeck_N: [0.12, 0.12, 0.009]
    stribeck_velocity: 0.05
    joint_stop_stiffness: [2000, 2000, 0.91]   # as in manus.yaml and vertical.yaml
    joint_stop_damping: [20, 20, 0.0046]
  encoder:
    counts_per_rev: [262144, 262144, 8000]   # assumed, as in manus.yaml and vertical.yaml
  ft_sensor:
    noise_std_N: 0.05
    bandwidth_hz: 300
    saturation_N: 130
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
  clock:                    # horizontal, at the height of the centre
    centre: [0.0, 0.5792, 0.18]   # P1, m (x, y, z)
    radius: 0.14            # m
    targets: 8
    p2_direction_deg: -90   # as on MIT-MANUS: P2 nearest the motor axis
    order: clockwise
    move_time_s: 1.5        # minimum-jerk movement time
    dwell_time_s: 1.0
# Interaction laws (controllers/, docs/controllers/*.md), task space (x, y, z).
controller:
  name: simple
  simple:
    # MANUS carries the 7.7 kg module here (about 12 kg at the handle): damping
    # for ζ ≈ 0.6 at 1000 N/m keeps the clock moves inside the 14 N·m bound.
    stiffness: [1000, 1000, 200]
    damping: [130, 130, 40]
    gravity_compensation: true
  joint:                      # joint space (000 eq. 3 as printed): N·m/rad, N·m·s/rad
    stiffness: [50, 50, 0.0018]   # screw: 200 N/m × (19 mm / 2π)² per motor radian
    damping: [15, 15, 0.00037]    # ζ ≈ 0.6 with ~3 kg·m² per planar joint; screw: 40 N·s/m × (19 mm / 2π)²
  force-feedback:
    stiffness: [200, 200, 100]
    damping: [60, 60, 20]
    force_gain: 1
    gravity_compensation: true
  nac:
    stiffness: [200, 200, 100]
    damping: [60, 60, 10]
    mass_scale: 1.0
    velocity_gain: [300, 300, 600]
    integral_gain: [600, 600, 1200]
    rolloff_hz: 150
    integral_limit_N: [10, 10, 40]
    gravity_compensation: true
  mic:                        # 002 eq. (2)-(17) (docs/controllers/minimal_intervention.md)
    # No hand in this file's plant: eq. (17)'s settled spring, K_x* e = gain·e²/decay,
    # must beat the arm's and the nut's friction a centimetre from the target.
    stiffness_gain: 20000
    gravity_compensation: true
    # 002 eq. (18)-(21): adaptive arm-weight support along z, in every mode
    weight_support: true
    weight_stiffness: 1000    # k_pg, N/m (eq. 20)
    weight_damping: 50        # k_vg, N·s/m
    weight_gain: 10           # k_g0 per second (eq. 21): F_gff rises by 10 N/s per N of F_gfb
    weight_decay: 0.2         # eta_g per second: the support decays ~18 % per second when not needed
    weight_max_N: 40
  passivity:
    controller: true
    max_damping: 1000
    max_force_N: 60
  safety:
    force_limit_N: 250
    velocity_limit: 1.5
    max_missed_ticks: 10      # 10 ms without a tick (the drive holds the last torque): a stall; fewer are resumed
