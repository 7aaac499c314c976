# oe_astro_nextsat with the attitude hardware a controller faces (issue 11): four reaction wheels,
# twelve 1 N hydrazine thrusters in six couples fed by a tank of their own, an IMU and a star
# tracker on ASTRO. Masses, transfer, orbit and environment are the thesis case's (30 kg of
# ASTRO's 252 kg are the thrusters').
# Values: [V] confirmed, [U] unconfirmed, [P] proposed (PHYSICS.md §5.1, §5.5).
version: 1
name: oe_astro_nextsat_gnc
description: Orbital Express ASTRO -> NextSat with reaction wheels, RCS thrusters, an IMU and a star tracker on ASTRO
bodies:   # as oe_astro_nextsat; the wheels' mass and spin inertia are part of ASTRO's [P]
  - {name: astro,   mass: 700.0, shape: {type: box, size: [1.8, 1.8, 1.8]}, position: [-0.9, 0.0, 0.0]}
  - {name: nextsat, mass: 200.0, shape: {type: box, size: [1.0, 1.0, 1.0]}, position: [0.5, 0.0, 0.0]}
tanks:
  - {name: donor,    body: astro,   model: uniform, capacity: 300.0, fuel: 222.0}  # 252 kg less the RCS load [P]
  - {name: receiver, body: nextsat, model: uniform, capacity: 45.0,  fuel: 26.0}
  - {name: rcs,      body: astro,   model: sphere, radius: 0.2, position: [-0.9, 0.0, 0.0], capacity: 40.0, fuel: 30.0}  # ASTRO's attitude-control hydrazine [P]
transfer: {from: donor, to: receiver, rate: 0.01, max_rate: 0.05, amount: 14.5}
orbit: {altitude: 490.0e3, inclination_deg: 46.0, epoch: "2007-04-01T00:00:00Z"}
attitude: {frame: lvlh, euler_321_deg: [0.0, 0.0, 0.0], angular_velocity: [0.0, 0.01, 0.005]}
environment: {gravity_gradient: true, drag: {cd: 2.2}, srp: true, plume: false}
actuators:
  # 12 N m s class wheels (J 0.02 kg m², 6000 rpm, 0.2 N m) in a pyramid, 54.74° from +x [P]
  reaction_wheels:
    - {name: rw1, axis: [1.0,  1.0,  1.0], inertia: 0.02, max_torque: 0.2, max_speed: 628.3, friction: {coulomb: 5.0e-4, viscous: 2.0e-6}}
    - {name: rw2, axis: [1.0, -1.0,  1.0], inertia: 0.02, max_torque: 0.2, max_speed: 628.3, friction: {coulomb: 5.0e-4, viscous: 2.0e-6}}
    - {name: rw3, axis: [1.0, -1.0, -1.0], inertia: 0.02, max_torque: 0.2, max_speed: 628.3, friction: {coulomb: 5.0e-4, viscous: 2.0e-6}}
    - {name: rw4, axis: [1.0,  1.0, -1.0], inertia: 0.02, max_torque: 0.2, max_speed: 628.3, friction: {coulomb: 5.0e-4, viscous: 2.0e-6}}
  # 1 N, Isp 220 s, 10 ms minimum on-time (one step of sim_node at its default 100 Hz), in couples (no net force) about +-x, +-y, +-z [P]
  thrusters:
    - {name: px1, body: astro, position: [-0.9,  0.9,  0.0], direction: [0.0, 0.0, -1.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: px2, body: astro, position: [-0.9, -0.9,  0.0], direction: [0.0, 0.0,  1.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: mx1, body: astro, position: [-0.9,  0.9,  0.0], direction: [0.0, 0.0,  1.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: mx2, body: astro, position: [-0.9, -0.9,  0.0], direction: [0.0, 0.0, -1.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: py1, body: astro, position: [-0.9,  0.0,  0.9], direction: [-1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: py2, body: astro, position: [-0.9,  0.0, -0.9], direction: [ 1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: my1, body: astro, position: [-0.9,  0.0,  0.9], direction: [ 1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: my2, body: astro, position: [-0.9,  0.0, -0.9], direction: [-1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: pz1, body: astro, position: [-0.9,  0.9,  0.0], direction: [ 1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: pz2, body: astro, position: [-0.9, -0.9,  0.0], direction: [-1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: mz1, body: astro, position: [-0.9,  0.9,  0.0], direction: [-1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
    - {name: mz2, body: astro, position: [-0.9, -0.9,  0.0], direction: [ 1.0, 0.0, 0.0], thrust: 1.0, isp: 220.0, tank: rcs, min_on_s: 0.01}
sensors:
  seed: 7
  # navigation-grade gyro (0.005 deg/sqrt(h) ARW, 0.005 deg/h bias instability) at 100 Hz [P]
  imu: {rate_hz: 100.0, gyro_noise_density: 1.45e-6, gyro_bias_instability: 2.4e-8, gyro_random_walk: 1.0e-9, initial_bias: [1.0e-5, -5.0e-6, 8.0e-6], accel_noise_density: 4.9e-4, position: [-0.9, 0.3, 0.2]}
  # 5 arcsec across, 35 arcsec about the boresight, canted 30 deg from -z (zenith) toward -y [P]
  star_tracker: {rate_hz: 5.0, noise_cross_arcsec: 5.0, noise_roll_arcsec: 35.0, boresight: [0.0, -0.5, -0.866], sun_exclusion_deg: 30.0}
