# MIT-MANUS, the planar therapy robot (000 eq. (2); inertias from 004 Tables I, III).
# Geometry, masses, inertias and joint limits are in manus.urdf; this file holds
# what URDF cannot say. Schema: docs/robots/robot_files.md.
robot:
  name: manus
  type: five_bar
  urdf: manus.urdf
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
    peak_torque: [14, 14]       # N·m; 004's torque bound (the continuous rating, URDF effort, is the same)
    torque_constant: [0, 0]     # N·m/A; not published (0 = not given; the HAL then commands torque)
  friction:                     # per motor; 000: < 2 N Coulomb and < 4 N·s/m at the handle
    coulomb: [0.3, 0.3]         # N·m  (≈ 1.2 N at ~0.5 m lever)
    viscous: [0.4, 0.4]         # N·m·s/rad (≈ 1.6 N·s/m)
    smoothing_velocity: 0.01    # rad/s
  workspace:                    # 46 cm x 38 cm usable area centred 0.6 m from the motor axis (000)
    min: [-0.23, 0.41]
    max: [0.23, 0.79]
# Ellipsoid analysis (backdrive-ellipses; docs/ellipsoids.md), at the points
# P1..P9 of the clock task (task.clock below).
analysis:
  torque_bound: [14, 14]    # N·m, 004 section IV.B (direct drive: the paper's and the physical bound agree)
  bound_convention: paper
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
  # The clock task: one definition for the task stage, the ellipsoid tables and
  # the identification. The centre and the choice of P2 are identified from 004
  # Tables I and III together with the inertias (backdrive-sysid manus-tables;
  # docs/identification.md).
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
  excite:                   # --task excite: a multisine about the start for backdrive-sysid (docs/identification.md)
    amplitude_m: [0.06, 0.06]   # m, well inside robot.workspace; a larger or faster one makes the 2000 N/m
                                # simple law ask for more than the 14 N·m peak torque (torque_limit)
    frequency_hz: [0.2, 1.5]
    sines: 8                # per axis; x and y get interleaved frequencies
    phases: schroeder
    fade_s: 2.0
    duration_s: 60
    max_velocity: 0.5       # m/s per axis (safety.velocity_limit 1.5)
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
    velocity_gain: [300, 300]   # N·s/m (the handle inertia is ~1-3 kg)
    integral_gain: [600, 600]
    rolloff_hz: 150
    integral_limit_N: [10, 10]
    gravity_compensation: true
  channel:                    # 000 eq. (8)-(10): the back-wall minimum-jerk channel (docs/controllers/channel.md)
    aim_stiffness: 200          # k [N/m] across the axis and past the target (000 Fig. 5: ~215 -> ~155 N/m);
                                # the progressive algorithm's k, when the task gives one, replaces it
    back_wall_stiffness: 1000   # k_bw [N/m], constant (000): a passive arm trails the wall by < 1 cm
    damping: 20                 # b [N·s/m]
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

# The robot's drives on a CANopen bus (--hal socketcan, backdrive-simdrive; docs/can.md).
# MIT-MANUS is direct drive: one motor revolution is one joint revolution. The
# scaling below is a laboratory's example (a 2^20-count absolute encoder, a
# motor rated at the 14 N·m peak of robot.peak_torque); put in your drives' own.
hal:
  can_interface: can0
  bitrate: 1000000
  # Two drives and the F/T sensor at 1 kHz take 806 us of each 1000 us cycle without stuffing, 970 us
  # (97 %) with the worst-case stuffing of every frame: above the default 0.9 (without the sensor:
  # 835 us). A 500 Hz loop, or the sensor on a bus of its own, restores the margin (docs/can.md, Bus load).
  max_bus_load: 0.98
  heartbeat_ms: 20
  heartbeat_timeout_s: 0.05
  pdo_timeout_s: 0.01
  drives:
    - {node: 1, counts_per_rev: 1048576, gear_ratio: 1, rated_torque_Nm: 14, max_torque_per_mille: 1000}
    - {node: 2, counts_per_rev: 1048576, gear_ratio: 1, rated_torque_Nm: 14, max_torque_per_mille: 1000}
  ft_sensor:                  # the handle's F/T sensor on the same bus (docs/can.md, F/T sensor on CAN)
    force_id: 0x1A5           # Fx Fy Fz int16, sequence counter, status: 8 bytes on every SYNC
    counts_per_N: 20          # 0.05 N per count, ±1638 N
    axes: [x, y]              # the planar task's x and y are the sensor's x and y (sim.ft_sensor.yaw_deg 0)
    synchronous: true         # timeout_s: pdo_timeout_s unless given
