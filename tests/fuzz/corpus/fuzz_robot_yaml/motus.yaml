# CBM-Motus, the Cartesian rehabilitation robot (004 eq. (1)-(6)).
robot:
  name: motus
  type: cartesian_belt
  urdf: motus.urdf
  cartesian_belt:
    joints: [d1, d2]           # x = d1, y = d2 (004 eq. (1))
    pulley_radius: 0.025       # R, m
    motor_inertia: 2.0e-4      # I_m, kg·m² (assumed; 004 gives only the total)
    pulley_inertia: 2.8125e-5  # I_p, kg·m² (assumed)
    pulleys_per_module: 6      # 004 eq. (4): I_m1 = I_m + 6 I_p
  actuators:                   # Aerotech BM 250 (004)
    rated_torque: [2, 2]       # N·m -> 80 N belt force (URDF effort)
    peak_torque: [5, 5]        # N·m -> 200 N
    torque_constant: [0, 0]    # N·m/A; not published
  friction:
    viscous: 1.53              # N·s/m, f_v of 004 eq. (5)
    coulomb: 0.0               # 004's model has none
# Ellipsoid analysis (backdrive-ellipses; docs/ellipsoids.md).
analysis:                   # at the points P1..P9 of the clock task (task.clock below)
  torque_bound: [5, 5]      # 004's number: the 5 N·m motor peak torque, taken as the bound on the joint (belt) FORCE
  bound_convention: paper   # reproduces Tables II, IV (|E_v| = 2.59/5 = 0.52); --physical: the model's 200 N peak belt force
  note: "004 bounds the CBM-Motus joint forces by the motor's 5 N·m peak torque, read as 5 N; the physical peak belt force is 5 N·m / 0.025 m = 200 N (--physical)"
# Simulated plant, sensors and what holds the handle (--hal sim; docs/sim.md).
# Sensor figures are assumptions (004 does not publish them).
sim:
  seed: 1
  internal_rate_hz: 10000
  current_loop_time_constant_s: 0.0005
  latency_ticks: 1
  initial_handle_position: [0.0, 0.0]  # the clock centre P1
  plant:                               # the plant differs from the controller's model (as a real robot does):
    mass_scale: 1.05                   # 5 % heavier
    friction_scale: 1.2                # 20 % more viscous friction than 004's f_v,
    extra_coulomb: [0.5, 0.5]          # N of Coulomb friction per belt axis (004's model has none)
    joint_stop_stiffness: [100000, 100000]   # N/m end stops at the ends of the 550 mm travel
    joint_stop_damping: [500, 500]
  encoder:
    counts_per_metre: [50930, 50930]   # 8000 counts/rev on a 25 mm pulley (assumed)
  ft_sensor:
    noise_std_N: 0.05
    bandwidth_hz: 300
    saturation_N: 130
  environment:
    type: patient
    strength_N: 15
    onset_delay_s: 0.3
    movement_duration_s: 1.5
    drift_m: 0.01
    tremor_amplitude_N: 0.3
    tremor_frequency_hz: 6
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
  clock:                    # one definition for the task stage and the ellipsoid tables
    centre: [0.0, 0.0]      # P1, m: the middle of the 550 mm square
    radius: 0.14            # m
    targets: 8
    p2_direction_deg: 90
    order: clockwise
    move_time_s: 1.5        # minimum-jerk movement time
    dwell_time_s: 1.0
  excite:                   # --task excite: a multisine about the start for backdrive-sysid (docs/identification.md)
    amplitude_m: [0.1, 0.1] # m, within the 550 mm square; max_velocity lowers it to about 0.065 m
    frequency_hz: [0.2, 2.0]
    sines: 8                # per axis; x and y get interleaved frequencies
    phases: schroeder
    fade_s: 2.0
    duration_s: 60
    max_velocity: 0.6       # m/s per axis (safety.velocity_limit 1.5)
# Interaction laws (controllers/, docs/controllers/*.md).
controller:
  name: simple
  simple:
    stiffness: [500, 500]
    damping: [20, 20]
    gravity_compensation: true
  force-feedback:
    stiffness: [200, 200]
    damping: [10, 10]
    force_gain: 1
    gravity_compensation: true
  nac:
    stiffness: [200, 200]
    damping: [10, 10]
    mass_scale: 1.0
    velocity_gain: [300, 300]
    integral_gain: [600, 600]
    rolloff_hz: 150
    integral_limit_N: [10, 10]
    gravity_compensation: true
  admittance:               # the low-level admittance structure of 002 Fig. 5 beneath the law (docs/controllers/admittance.md)
    enabled: false          # true: law -> admittance -> passivity; admittance-zcl measures it with these values
    mass: [1, 1]            # m_c of jY_c = 1/(m_c s + b_c), kg (below ~0.5 kg unstable against a stiff hand)
    damping: [10, 10]       # b_c, N·s/m
    velocity_gain: [100, 100]     # k_p of jD, N·s/m
    position_gain: [1000, 1000]   # k_i of jD, N/m
    friction_compensation: true   # the model's friction in jZ_r-hat
    inertia_compensation: 0       # share of the model's inertia in jZ_r-hat (needs q-ddot: see the docs)
  passivity:
    controller: false
    max_damping: 500
    max_force_N: 40
  safety:
    force_limit_N: 150
    velocity_limit: 1.5
    max_missed_ticks: 10      # 10 ms without a tick (the drive holds the last torque): a stall; fewer are resumed
