# Orbital Express, Scenario 0-1 (1 Apr 2007): ASTRO pushes 14.5 kg of hydrazine into NextSat.
# Values: [V] confirmed, [U] unconfirmed, [P] proposed (PHYSICS.md §5.1, §5.5).
version: 1
name: oe_astro_nextsat
description: Orbital Express ASTRO -> NextSat, 14.5 kg hydrazine at 0.01 kg/s (heavy to light, damping)
bodies:   # dry structures; ASTRO 952 kg and NextSat 226 kg at launch [V], dry split [P]
  - {name: astro,   mass: 700.0, shape: {type: box, size: [1.8, 1.8, 1.8]}, position: [-0.9, 0.0, 0.0]}  # 1.8 m cube [P]
  - {name: nextsat, mass: 200.0, shape: {type: box, size: [1.0, 1.0, 1.0]}, position: [0.5, 0.0, 0.0]}   # 1.0 m cube [P]
tanks:    # propellant spread through each cube (the thesis's reading, PHYSICS.md §1.3) [P]
  - {name: donor,    body: astro,   model: uniform, capacity: 300.0, fuel: 252.0}  # 700 + 252 = 952 kg [V]
  - {name: receiver, body: nextsat, model: uniform, capacity: 45.0,  fuel: 26.0}   # 200 + 26 = 226 kg [V]
transfer:
  from: donor
  to: receiver
  rate: 0.01       # kg/s: 14.5 kg in about 24 min [P]
  max_rate: 0.05   # kg/s, top of the proposed sweep [P]
  amount: 14.5     # kg, 31.97 lbm [V]
orbit: {altitude: 490.0e3, inclination_deg: 46.0, epoch: "2007-04-01T00:00:00Z"}   # orbit [U]; date of the first transfer [V]
attitude: {frame: lvlh, euler_321_deg: [0.0, 0.0, 0.0], angular_velocity: [0.0, 0.01, 0.005]}  # rates [P]
environment: {gravity_gradient: true, drag: {cd: 2.2}, srp: true, plume: false}
