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
  plant:                               # the plant differs from the controller's model (as a real robot does):
    mass_scale: 1.07                   # 7 % heavier (inertia and weight)
    friction_scale: 0.8                # 8 N of Coulomb friction at the nut instead of the modelled 10 N,
    stribeck_N: [0.009]                # N·m = 3 N at the nut of static friction above it (a shape the model lacks),
    stribeck_velocity: 6.6             # rad/s = 2 cm/s at the nut
    extra_viscous: [4.6e-5]            # N·m·s/rad = 5 N·s/m at the nut (the model has none)
    joint_stop_stiffness: [0.91]       # N·m/rad on the motor = 1e5 N/m at the nut (r = 19 mm / 2π)
    joint_stop_damping: [0.0046]       # = 500 N·s/m at the nut
  encoder:
    counts_per_rev: [8000]             # motor encoder (assumed): 2.4 µm of height per count
    measure_velocity: true             # the drive's velocity estimate (assumed), so the loop needs no
    velocity_noise_std: [0.01]         # low-pass of its own (rad/s ≈ 30 µm/s of noise at the nut)
  handle_encoder:                      # a linear scale on the carriage (assumed): the handle's height measured
    enabled: true                      # where the F/T sensor is, so the passivity observer pairs force and
    resolution_m: 1.0e-6               # motion at the same point (the screw and nut are compliant)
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
  velocity_cutoff_hz: 0                # the drive's velocity as measured: a low-pass would delay the passivity
                                       # controller's damping beyond its stability bound (docs/controllers/passivity.md)
  force_cutoff_hz: 150                 # interaction force: 1st-order low-pass (force feedback multiplies it by K_f)
  realtime: {enable: true, priority: 80, cpu: -1, lock_memory: true}

telemetry:                             # LCM telemetry (docs/telemetry.md)
  channel_prefix: ""
  ring_capacity: 8192

task:                                  # the task layer's reference (docs/runtime.md)
  name: clock                          # clock | hold
  clock:                    # one axis: a target is the centre + r·cos(angle − p2_direction)
    radius: 0.1             # m (centre: the handle's start, sim.initial_handle_position)
    targets: 4              # P2 up, P3 centre height, P4 down, P5 centre height
    move_time_s: 1.2        # minimum-jerk movement time
    dwell_time_s: 1.0
  excite:                   # --task excite: a multisine about the start for backdrive-sysid (docs/identification.md)
    amplitude_m: [0.1]      # m: the reference stays within 0.08..0.28 of the 0..0.36 m travel
    frequency_hz: [0.3, 3.0]
    sines: 8
    phases: schroeder
    fade_s: 2.0
    duration_s: 60
    max_velocity: 0.8       # m/s (safety.velocity_limit 0.9 m/s); this lowers the amplitude to 0.057 m.
                            # Run it with --controller nac: the simple law's 100 N/m spring cannot move the
                            # screw through its friction (the handle moves faster than 5 cm/s in 0.6 % of the
                            # samples, nac 60-70 %; docs/identification.md)
# Interaction laws (controllers/, docs/controllers/*.md). `name` is the law
# backdrive-run uses by default; each map holds one law's Params by field name.
# The values are those of the reproductions (backdrive-experiments eq7/fig3/nac).
controller:
  name: force-feedback
  simple:                     # 000 eq. (3)
    stiffness: [100]          # N/m
    damping: [20]             # N·s/m
    gravity_compensation: true
  joint:                      # joint space (000 eq. 3 as printed) on the motor angle
    stiffness: [0.00091]      # N·m/rad: 100 N/m × (19 mm / 2π)²
    damping: [0.00018]        # N·m·s/rad: 20 N·s/m × (19 mm / 2π)²
  force-feedback:             # 000 eq. (5)-(7): F_a = F_pd + K_f (F_pd + F_e)
    stiffness: [100]
    damping: [20]
    force_gain: 5             # K_f (000: 5)
    gravity_compensation: true   # false: gravity felt divided by 1 + K_f, as in eq. (7)
  nac:                        # natural admittance (Newman, 000 [17])
    stiffness: [100]
    damping: [10]
    mass_scale: 1.1           # model mass / the model's natural inertia: at least the plant's (7 % heavier
                              # than the model): below it the port is active (docs/controllers/natural_admittance.md)
    velocity_gain: [1500]     # N·s/m (K_v·dt/M ≈ 0.27 at 1 kHz)
    integral_gain: [3000]     # N/m (small: a large K_i is not passive with friction)
    rolloff_hz: 150
    integral_limit_N: [40]
    gravity_compensation: true
  passivity:                  # Hannaford-Ryu observer (always) and controller
    controller: true             # on: K_f = 5 exceeds the module's m1/m2 = 0.57 (colgate)
    max_damping: 2000         # N·s/m: κ₁·m_a/Δt, the delayed-damper bound with one tick of latency (κ₁ = 1) on the
                              # actuator side of the compliant screw (rotor reflected: 2.0 kg); the rigid model's
                              # 5.5 kg would allow 5500, which chatters (docs/controllers/passivity.md)
    max_force_N: 100
  safety:                     # torque, joint and workspace limits come from the model
    force_limit_N: 250        # endpoint force the law may ask for (gravity excluded)
    velocity_limit: 0.9       # m/s (URDF lift velocity)
    workspace_stiffness: 5000
    workspace_damping: 50
    workspace_fault_depth: 0.01
    ft_saturation_N: 300      # the F/T sensor of sim.ft_sensor
    frozen_force_change_N: 30 # N: above twice the nut's breakaway friction (~10 N Coulomb + stiction), or a
                              # handle held by friction (or pressed on a stiff surface) reads as a frozen encoder
    frozen_velocity: 1.0      # rad/s (3 mm/s at the nut): far above one count (2.4 µm) per frozen_ticks (20 ms)
                              # plus the drive's velocity noise, or a slow motion reads as a frozen encoder
    max_missed_ticks: 10      # 10 ms without a tick (the drive holds the last torque): a stall; fewer are resumed
