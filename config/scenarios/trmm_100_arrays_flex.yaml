# trmm_100_arrays with flexible wings (issue 23): each wing is a rigid panel on a torsional spring
# and damper at its root edge (docs/physics.md, hinged panels). TRMM (hypothetical client)
# refuelled to 100 % of its 890 kg hydrazine load by a Restore-L-class servicer.
# Values: [V] confirmed, [U] unconfirmed, [P] proposed (PHYSICS.md §5.2, §5.5).
version: 1
name: trmm_100_arrays_flex
description: trmm_100_arrays with hinged wings, first bending mode near 0.5 Hz (springs at the roots)
bodies:
  - {name: servicer, mass: 3600.0, shape: {type: box, size: [2.5, 2.5, 2.5]}, position: [-1.25, 0.0, 0.0]}  # 5 t class, 2.5 m cube [P]
  - name: trmm
    mass: 2534.0     # dry 2634 kg [V] less the two wings below
    shape: {type: box, size: [4.0, 4.0, 4.0]}   # 4 m cube [P]
    position: [2.0, 0.0, 0.0]
    panels:          # two wings on +-y, cells facing +z; ~15 m tip to tip [U]; 50 kg each [P]
      # hinge along x at the root edge (y = +-2.3 m): out-of-plane bending. Stiffness for 0.5 Hz
      # on a held base [P]: k = (2 pi 0.5)^2 m b^2 / 3 = 3481 N m/rad (b = 4.6 m); damping 0.5 %
      # of critical [P]: c = 2 (0.005) sqrt(k m b^2 / 3) = 11.08 N m s/rad. Released from
      # 0.01 rad (4.6 cm at the tip) [P], so that the mode shows.
      - {name: array_py, size: [2.3, 4.6], axis: [1, 0, 0], normal: [0, 0, 1], position: [2.0, 4.6, 0.0], mass: 50.0,
         optical: {specular: 0.05, diffuse: 0.2},   # solar cells, PHYSICS.md §3.3 [P]
         hinge: {axis: [1, 0, 0], stiffness: 3481.0, damping: 11.08, angle0: 0.01}}
      - {name: array_my, size: [2.3, 4.6], axis: [1, 0, 0], normal: [0, 0, 1], position: [2.0, -4.6, 0.0], mass: 50.0,
         optical: {specular: 0.05, diffuse: 0.2},
         hinge: {axis: [1, 0, 0], stiffness: 3481.0, damping: 11.08, angle0: 0.01}}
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
