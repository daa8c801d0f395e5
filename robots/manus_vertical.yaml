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
  encoder:
    counts_per_rev: [262144, 262144, 8000]   # assumed, as in manus.yaml and vertical.yaml
  ft_sensor:
    noise_std_N: 0.05
    bandwidth_hz: 300
    saturation_N: 130
  environment:
    type: none
  faults: []
