# centaur_10 with its transfer line routed 1 m off the docking axis (issue 10): the line leaves the
# tanker's centroid, runs parallel to the axis through the docking interface at y = 1 m and enters
# the receiver's centroid, so the flowing propellant carries h_rel = 2 ṁ b D about the COM.
# Values: [V] confirmed, [U] unconfirmed, [P] proposed (PHYSICS.md §5.3, §5.5).
version: 1
name: centaur_10_offaxis_line
description: centaur_10 with the transfer line 1 m off the docking axis (h_rel = 2 mdot b D = 227 N m s)
bodies:
  - {name: tanker,   mass: 2247.0, shape: {type: cylinder, radius: 1.525, length: 12.68, axis: x}, position: [-6.34, 0.0, 0.0]}  # Centaur III: dry 2247 kg, 12.68 m, 3.05 m dia [V]
  - {name: receiver, mass: 2100.0, shape: {type: cylinder, radius: 1.525, length: 10.0,  axis: x}, position: [5.0, 0.0, 0.0]}    # Centaur II: dry ~2000 kg, ~10 m [U]; 2100 kg [P]
tanks:    # propellant spread through each cylinder (the thesis's reading, PHYSICS.md §1.3) [P]
  - {name: donor,    body: tanker,   model: uniform, capacity: 20830.0, fuel: 20830.0}  # 20830 kg LH2/LOX [V]
  - {name: receiver, body: receiver, model: uniform, capacity: 16800.0, fuel: 0.0}      # ~16800 kg load [U]
transfer:
  from: donor
  to: receiver
  rate: 10       # kg/s (thesis case) [V]
  max_rate: 10.0   # kg/s, fastest thesis case [V]
  amount: 16800.0  # kg [P]
  line: [[-6.34, 1.0, 0.0], [5.0, 1.0, 0.0]]  # waypoints, m: 1 m off the axis, through the interface at (0, 1, 0) [P]
  line_mass: 150.0  # kg: a 10 cm bore, 14 m line of LOX/LH2 mix at ~1000 kg/m^3 [P]
orbit: {altitude: 400.0e3, inclination_deg: 28.5}   # [P]
attitude: {frame: lvlh, euler_321_deg: [0.0, 0.0, 0.0], angular_velocity: [0.0, 0.01, 0.005]}  # rates [P]
environment: {gravity_gradient: true, drag: {cd: 2.4}, srp: true, plume: false}
