# Test fixture: a general (non-coaxial) five-bar on a tilted table.
robot:
  name: five_bar_general
  type: five_bar
  urdf: five_bar_general.urdf
  five_bar:
    actuated_joints: [left_motor, right_motor]
    distal_joints: [left_elbow, right_elbow]
    closure_links: [left_tip, right_tip]
    handle_link: left_tip
    loop: general
    assembly: 1
    ik_branch: [1, -1]
    gravity_world: [0.0, -1.7]
    singular_sigma_min: 0.01
    singular_loop_sin_min: 0.05
  actuators:
    rotor_inertia: [0.002, 0.0025]
    torque_constant: [0.1, 0.1]
  friction:
    coulomb: [0.05, 0.08]
    viscous: [0.01, 0.02]
    smoothing_velocity: 0.02
    coulomb_profile: [[[0.0, 0.05], [1.5, 0.1], [3.0, 0.05]], ~]
  workspace:
    min: [-0.08, 0.30]
    max: [0.08, 0.42]
