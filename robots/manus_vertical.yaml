# MIT-MANUS carrying the vertical module: the 3-DOF composite (x, y, z).
# q = (shoulder, forearm, screw motor), x = (x, y, z).
robot:
  name: manus_vertical
  type: manus_vertical
  planar: manus.yaml
  vertical: vertical.yaml
  carried_mass: 7.7        # kg, the whole module at the five-bar handle (000: "a mass of 7.7 kg")
