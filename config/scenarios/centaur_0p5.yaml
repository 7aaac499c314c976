# Cryogenic transfer from a full Centaur III tanker into an empty Centaur II, docked end to end.
# Values: [V] confirmed, [U] unconfirmed, [P] proposed (PHYSICS.md §5.3, §5.5).
version: 1
name: centaur_0p5
description: Centaur III tanker -> Centaur II, 16.8 t LH2/LOX at 0.5 kg/s (masses cross equality, I peaks)
bodies:
  - {name: tanker,   mass: 2247.0, shape: {type: cylinder, radius: 1.525, length: 12.68, axis: x}, position: [-6.34, 0.0, 0.0]}  # Centaur III: dry 2247 kg, 12.68 m, 3.05 m dia [V]
  - {name: receiver, mass: 2100.0, shape: {type: cylinder, radius: 1.525, length: 10.0,  axis: x}, position: [5.0, 0.0, 0.0]}    # Centaur II: dry ~2000 kg, ~10 m [U]; 2100 kg [P]
tanks:    # propellant spread through each cylinder (the thesis's reading, PHYSICS.md §1.3) [P]
  - {name: donor,    body: tanker,   model: uniform, capacity: 20830.0, fuel: 20830.0}  # 20830 kg LH2/LOX [V]
  - {name: receiver, body: receiver, model: uniform, capacity: 16800.0, fuel: 0.0}      # ~16800 kg load [U]
transfer:
  from: donor
  to: receiver
  rate: 0.5       # kg/s (thesis case) [V]
  max_rate: 10.0   # kg/s, fastest thesis case [V]
  amount: 16800.0  # kg [P]
orbit: {altitude: 400.0e3, inclination_deg: 28.5}   # [P]
attitude: {frame: lvlh, euler_321_deg: [0.0, 0.0, 0.0], angular_velocity: [0.0, 0.01, 0.005]}  # rates [P]
environment: {gravity_gradient: true, drag: {cd: 2.4}, srp: true, plume: false}
