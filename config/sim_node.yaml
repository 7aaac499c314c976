# sim_node parameters (defaults). Use: sim_node --ros-args --params-file config/sim_node.yaml
sim_node:
  ros__parameters:
    allow_live_limits: false        # true: max_control_torque may be set after start
    name_check_s: 5.0               # wall s after start in which a same-named node stops this one
    scenario: oe_astro_nextsat      # built-in name or path to a scenario .yaml
    rate_hz: 100.0                  # integration and output steps per sim second
    real_time_factor: 1.0           # sim s per wall s; 0 = as fast as possible
    lockstep: false                 # wait for a control torque stamped with each step
    lockstep_timeout_s: 1.0         # wall s to wait in lockstep before holding the last torque
    publish_clock: true             # /clock every step
    control_timeout_s: 1.0          # sim s after which a control torque drops to zero (0: never)
    max_control_torque: 10.0        # N·m, norm limit on control torques
    start_paused: false             # hold at step 0 until refuel/pause {data: false}
    wait_for_subscribers: 0         # hold step 0 until every state topic has this many subscribers
    duration_s: 0.0                 # sim s to run; 0 = until stopped
    record: ''                      # log directory to write (rosbag2 MCAP); empty = none
    state_reliability: reliable     # QoS of state topics: reliable | best_effort
    state_depth: 1000               # history of state topics: steps a slow reliable reader may lag
    status_period_s: 5.0            # wall s between status lines; 0 = none
    markers_hz: 10.0                # refuel/markers per wall s at most; 0 = none
