# The 6-D test body (docs/robots/rigid_handle.md): a free rigid handle for the
# full-pose minimal-intervention experiment (backdrive-experiments run mic-pose).
# Not a robot the tools drive (backdrive-run refuses it); typed loading only,
# load_model<RigidHandle>. q = [p; r]: the centre of mass [m] and the rotation
# vector of the orientation [rad]; the task velocity is the twist [v; ω].
robot:
  name: rigid_handle
  type: rigid_handle
  urdf: rigid_handle.urdf
  rigid_handle:
    joint: free                # the URDF's floating joint; its child is the handle
    gravity_world: [0, 0, -9.81]
    linear_viscous: 2.0        # N·s/m (assumed)
    angular_viscous: 0.02      # N·m·s/rad (assumed)
    peak_force_N: 60           # per axis
    peak_torque_Nm: 4          # per axis (generalised torque on r)
    max_speed: 2.0             # m/s per axis
    max_angular_speed: 10.0    # rad/s per axis of r-dot

# Simulated plant and sensors (docs/sim.md); figures assumed.
sim:
  seed: 1
  internal_rate_hz: 10000
  current_loop_time_constant_s: 0.0005
  latency_ticks: 1
  initial_handle_position: [0, 0, 0, 0, 0, 0]
  plant:                       # the plant differs from the controller's model:
    mass_scale: 1.05           # 5 % heavier (mass and inertia)
    friction_scale: 1.2        # 20 % more viscous friction
    extra_coulomb: [0.3, 0.3, 0.3, 0.01, 0.01, 0.01]   # N, N·m of Coulomb friction the model lacks
  encoder:
    counts_per_metre: [100000, 100000, 100000, 0, 0, 0]  # 10 µm
    counts_per_rev: [0, 0, 0, 65536, 65536, 65536]       # on the rotation vector's coordinates
  ft_sensor:
    noise_std_N: 0.05
    bandwidth_hz: 300
  environment:
    type: none
  faults: []

loop:
  rate_hz: 1000
  max_consecutive_overruns: 10
  ramp_down_s: 0.2
  velocity_cutoff_hz: 50
  force_cutoff_hz: 30
  realtime: {enable: true, priority: 80, cpu: -1, lock_memory: true}

task:
  name: hold

controller:
  name: mic
  mic:
    reference: feedforward
    damping_along: 10
    damping_across: 10
    stiffness_initial: 100
    stiffness_gain: 20000
    stiffness_decay: 0.5
    stiffness_epsilon_m: 0.005
    stiffness_max: 1000
    move_time_s: 1.5
    max_force_N: 40
    gravity_compensation: true
    weight_support: true       # 002 eq. (18)-(21): carries the weight the model's compensation misses (the plant is heavier)
    weight_stiffness: 1000
    weight_damping: 50
    weight_gain: 10
    weight_decay: 0.2
    weight_max_N: 10
    orientation_damping_along: 0.1      # N·m·s/rad, about phi_z behind the reference
    orientation_damping_across: 0.1     # N·m·s/rad, the viscous medium about the cross axes
    orientation_stiffness_initial: 1.0  # N·m/rad
    orientation_stiffness_gain: 50      # eq. (17)'s K_0/dt for the angle
    orientation_stiffness_decay: 0.5
    orientation_stiffness_epsilon_rad: 0.02
    orientation_stiffness_max: 10
    max_torque_Nm: 3
  passivity:
    controller: false
  safety:
    force_limit_N: 150
    velocity_limit: 5.0
    max_missed_ticks: 10
