# centaur_10 with propellant slosh in both tanks (issue 10): one equivalent spring-mass-damper per
# tank (NASA SP-106), moving across the tank axis. In orbit the restoring acceleration is small and
# the values are proposals to vary, not measurements.
# Values: [V] confirmed, [U] unconfirmed, [P] proposed (PHYSICS.md §5.3, §5.5).
version: 1
name: centaur_10_slosh
description: centaur_10 with lateral slosh in both tanks (20 % of the fuel, 0.1 Hz, zeta 0.005)
bodies:
  - {name: tanker,   mass: 2247.0, shape: {type: cylinder, radius: 1.525, length: 12.68, axis: x}, position: [-6.34, 0.0, 0.0]}  # Centaur III: dry 2247 kg, 12.68 m, 3.05 m dia [V]
  - {name: receiver, mass: 2100.0, shape: {type: cylinder, radius: 1.525, length: 10.0,  axis: x}, position: [5.0, 0.0, 0.0]}    # Centaur II: dry ~2000 kg, ~10 m [U]; 2100 kg [P]
tanks:    # propellant spread through each cylinder (the thesis's reading, PHYSICS.md §1.3) [P]
  - {name: donor,    body: tanker,   model: uniform, capacity: 20830.0, fuel: 20830.0,  # 20830 kg LH2/LOX [V]
     slosh: {mass_fraction: 0.2, frequency_hz: 0.1, damping_ratio: 0.005, axes: [y, z]}}  # [P]
  - {name: receiver, body: receiver, model: uniform, capacity: 16800.0, fuel: 0.0,      # ~16800 kg load [U]
     slosh: {mass_fraction: 0.2, frequency_hz: 0.1, damping_ratio: 0.005, axes: [y, z]}}  # [P]
transfer:
  from: donor
  to: receiver
  rate: 10       # kg/s (thesis case) [V]
  max_rate: 10.0   # kg/s, fastest thesis case [V]
  amount: 16800.0  # kg [P]
orbit: {altitude: 400.0e3, inclination_deg: 28.5}   # [P]
attitude: {frame: lvlh, euler_321_deg: [0.0, 0.0, 0.0], angular_velocity: [0.0, 0.01, 0.005]}  # rates [P]
environment: {gravity_gradient: true, drag: {cd: 2.4}, srp: true, plume: false}
