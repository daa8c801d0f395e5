# MIT-MANUS as paper 000 describes it: the original planar therapy robot
# (000 §II.A: 45 N, Coulomb friction below 2 N, viscous damping below 4 N·s/m,
# endpoint inertia below 1.7 kg, a 38 x 46 cm workspace). manus.yaml is the
# machine of paper 004 (redesigned to carry the wrist robot, heavier: the
# ellipsoid tables' robot); this file is 000's, on which the claims of 000 are
# run (backdrive-experiments manus-backdrive). The same geometry; inertias,
# friction and torque limits are assumptions sized to 000's figures
# (manus_000.urdf says how). Schema: docs/robots/robot_files.md.
robot:
  name: manus_000
  type: five_bar
  urdf: manus_000.urdf
  five_bar:
    actuated_joints: [shoulder, crank_joint]   # on the common motor axis (d = 0)
    distal_joints: [elbow, rod_pivot]
    closure_links: [forearm_tail, rod_end]     # these two points coincide: the loop closure C
    handle_link: handle
    loop: parallelogram                        # upper arm = rod, crank = forearm tail
    ik_branch: [1, 1]                          # elbow to the left of the shoulder-handle line
    gravity_world: [0, 0]                      # horizontal table: structure bears vertical loads
    singular_sigma_min: 0.01                   # m/rad
  actuators:
    rotor_inertia: [0, 0]       # kg·m²; already lumped into the identified link inertias
    peak_torque: [25, 25]       # N·m (assumed): 45 N at the handle over the whole workspace
    torque_constant: [0, 0]     # N·m/A; not published (0 = not given; the HAL then commands torque)
  friction:                     # per motor; 000: < 2 N Coulomb and < 4 N·s/m at the handle
    coulomb: [0.25, 0.25]       # N·m (assumed; ≈ 0.5 N per motor at ~0.5 m lever)
    viscous: [0.1, 0.1]         # N·m·s/rad (assumed; 1-3 N·s/m at the handle, the most near the motor axis)
    smoothing_velocity: 0.01    # rad/s
  workspace:                    # 46 cm x 38 cm usable area centred 0.6 m from the motor axis (000)
    min: [-0.23, 0.41]
    max: [0.23, 0.79]
# Simulated plant, sensors and what holds the handle (--hal sim; docs/sim.md).
# Sensor figures are assumptions (000 and 004 do not publish them).
sim:
  seed: 1
  internal_rate_hz: 10000              # RK4
  current_loop_time_constant_s: 0.0005
  latency_ticks: 1                     # torque written at tick k acts during tick k+1
  initial_handle_position: [0.0, 0.5792]   # the clock centre P1
  plant:                               # the plant differs from the controller's model (as a real robot does):
    mass_scale: 1.05                   # 5 % heavier
    friction_scale: 0.8                # less Coulomb and viscous friction than modelled,
    stribeck_N: [0.12, 0.12]           # N·m of static friction above Coulomb (a shape the model lacks),
    stribeck_velocity: 0.05            # rad/s, decaying as exp(−(q̇/v_s)²)
    joint_stop_stiffness: [2000, 2000]   # N·m/rad end stops at the URDF joint limits
    joint_stop_damping: [20, 20]
  encoder:
    counts_per_rev: [262144, 262144]   # 18-bit (assumed): 12 µm at a 0.5 m lever
  ft_sensor:
    noise_std_N: 0.05
    bias_N: [0.1, -0.05]
    bandwidth_hz: 300
    saturation_N: 130
    yaw_deg: 0
  environment:                         # the demo: a patient reaching for the clock targets
    type: patient
    strength_N: 15
    onset_delay_s: 0.3
    movement_duration_s: 1.5
    drift_m: 0.01
    tremor_amplitude_N: 0.3
    tremor_frequency_hz: 6
    stiffness: 300
    damping: 20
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

task:                                  # the task stage (docs/runtime.md)
  name: clock                          # clock | hold
  # The clock task, placed as on 004's machine (the same geometry).
  clock:
    centre: [0.0, 0.5792]   # P1, m: motor axis at the origin, r_c = 0.5792 m along +y
    radius: 0.14            # m, the eight targets P2..P9
    targets: 8
    p2_direction_deg: -90   # P2 on the symmetry axis, nearest the motor axis (0, r_c - 0.14)
    order: clockwise        # P3..P9 in 45-degree steps, seen from above
    move_time_s: 1.5        # minimum-jerk movement time
    dwell_time_s: 1.0
    # The game (000 section III; docs/therapy.md): the reference (the channel's
    # back wall) waits until the hand moves along the target axis faster than
    # 40 % of the minimum-jerk peak speed (IMT's threshold) or 0.5 s pass.
    initiation_speed_fraction: 0.4
    initiation_timeout_s: 0.5
    hit_radius_m: 0.01
  therapy:                  # --task therapy --patient FILE (docs/therapy.md)
    games: 20
    move_time_s: 3.75       # a new patient's first t_m and k (000 Fig. 5's first session)
    aim_stiffness: 215
    law: channel
# Interaction laws (controllers/, docs/controllers/*.md). `name` is the law
# backdrive-run uses by default; each map holds one law's Params by field name.
controller:
  name: simple
  simple:                     # 000 eq. (3), Cartesian form τ = Jᵀ(K(x₀ − x) + B(ẋ₀ − ẋ))
    stiffness: [2000, 2000]   # N/m (000: "in excess of 2000 N/m"; backdrive-experiments manus-stiffness)
    damping: [30, 30]         # N·s/m
    gravity_compensation: true
  force-feedback:             # 000 eq. (5)-(7) in task space
    stiffness: [200, 200]
    damping: [10, 10]
    force_gain: 1
    gravity_compensation: true
  nac:
    stiffness: [200, 200]
    damping: [10, 10]
    mass_scale: 1.1           # at least the plant's (sim.plant.mass_scale 1.05): below it the port is active
                              # (docs/controllers/natural_admittance.md)
    velocity_gain: [150, 150]   # N·s/m: K_v·dt/λ_min(Λ) ≈ 0.25 on 000's lighter arm (λ_min ≈ 0.6 kg)
    integral_gain: [300, 300]
    rolloff_hz: 150
    integral_limit_N: [10, 10]
    gravity_compensation: true
  channel:                    # 000 eq. (8)-(10): the back-wall minimum-jerk channel (docs/controllers/channel.md)
    aim_stiffness: 200          # k [N/m] across the axis and past the target (000 Fig. 5: ~215 -> ~155 N/m);
                                # the progressive algorithm's k, when the task gives one, replaces it
    back_wall_stiffness: 1000   # k_bw [N/m], constant (000): a passive arm trails the wall by < 1 cm
    damping: 20                 # b [N·s/m]
    gravity_compensation: true
  mic:                        # 002 eq. (2)-(17): the minimal-intervention controller (docs/controllers/minimal_intervention.md)
    reference: feedforward      # eq. (13); feedback: the Hoff-Arbib form, eq. (14)
    damping_along: 10           # K_dz [N·s/m] along ψ_z, behind the reference only (at least 2ζ√(K_x m_ψ))
    damping_across: 10          # K_d⊥ [N·s/m]: the viscous medium across ψ_z, always
    damping_ahead: 0            # along ψ_z while ahead: nothing (= damping_along is eq. 15 as printed)
    damping_ratio: 1            # ζ of the axial damping on the robot's own inertia along ψ_z
    stiffness_initial: 100      # K_x [N/m] at the start of a session
    # K_x* = gain·lag/decay for a steady lag, a force gain·lag²/decay: 5 N at 2.2 mm, enough to
    # bring a passive arm's 7 N of tone (50 N/m over the 14 cm move) within 5 mm of the target
    # 1 s after t_f (backdrive-experiments run mic-passive)
    stiffness_gain: 200000      # K_0/Δt [N/m per m of lag per s]
    stiffness_decay: 0.2        # η_p/Δt [1/s]: η_p = 2e-4 per tick at 1 kHz
    stiffness_epsilon_m: 0.001  # ε [m]: below this lag K_x only decays
    stiffness_max: 2000         # N/m: what 000's MIT-MANUS renders stably (backdrive-experiments run manus-stiffness)
    max_force_N: 40             # |F| bound (then scaled to the joints' peak torque)
    gravity_compensation: true
  passivity:
    controller: false             # observe only: simple impedance on MANUS is passive
    max_damping: 500
    max_force_N: 40
  safety:
    force_limit_N: 100
    velocity_limit: 1.5
    workspace_stiffness: 2000   # N/m: 20 N at the 1 cm fault depth, within the motors' reach (5 kN/m saturates them at ~5 mm)
    workspace_damping: 50
    workspace_fault_depth: 0.01
    max_missed_ticks: 10      # 10 ms without a tick (the drive holds the last torque): a stall; fewer are resumed
