# TRMM (hypothetical client) refuelled to 100 % of its 890 kg hydrazine load by a Restore-L-class
# servicer. Values: [V] confirmed, [U] unconfirmed, [P] proposed (PHYSICS.md §5.2, §5.5).
version: 1
name: trmm_100
description: TRMM refuelled to 100 % (890.0 kg) by a 5 t servicer at 0.05 kg/s (heavy to light, damping)
bodies:
  - {name: servicer, mass: 3600.0, shape: {type: box, size: [2.5, 2.5, 2.5]}, position: [-1.25, 0.0, 0.0]}  # 5 t class, 2.5 m cube [P]
  - {name: trmm,     mass: 2634.0, shape: {type: box, size: [4.0, 4.0, 4.0]}, position: [2.0, 0.0, 0.0]}    # dry 2634 kg [V], 4 m cube [P]
tanks:    # propellant spread through each cube (the thesis's reading, PHYSICS.md §1.3) [P]
  - {name: donor,    body: servicer, model: uniform, capacity: 1500.0, fuel: 1400.0}  # 3600 + 1400 = 5000 kg [P]
  - {name: receiver, body: trmm,     model: uniform, capacity: 890.0,  fuel: 0.0}     # 890 kg load [V]; ran dry in 2014 [V]
transfer:
  from: donor
  to: receiver
  rate: 0.05       # kg/s: 890 kg in 4.9 h [P]
  max_rate: 0.2    # kg/s, top of the proposed sweep [P]
  amount: 890.0   # kg, 100 % of 890 kg (thesis case)
orbit: {altitude: 402.5e3, inclination_deg: 35.0}   # after the Aug 2001 boost [V]
attitude: {frame: lvlh, euler_321_deg: [0.0, 0.0, 0.0], angular_velocity: [0.0, 0.01, 0.005]}  # rates [P]
environment: {gravity_gradient: true, drag: {cd: 2.2}, srp: true, plume: false}
