"""Control laws, allocation and estimation (no ROS), shared by ros/pd_controller.py and by
``refuel simulate --controller pd``: pd.py (the PD law), allocation.py (wheels), mekf.py (the
attitude estimator), gnc.py (one control cycle from measurements to actuator commands) and
effort.py (what the control cost)."""
