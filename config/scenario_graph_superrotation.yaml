# Scenario: the ROS graph flies the default physics (King-Hele super-rotation, seed Eq. 1) with the boom at the
# coefficient model's zero-yaw-bias trim and a loose roll-yaw bound, so the flight logic seldom fires the coils.
# `magsat diagnose` then compares the recorded bag with the co-rotating prelaunch model (nominal_model.yaml).
/**:
  ros__parameters:
    trim_boom_length_initial_m: 6.977       # seed Eqs. 8-9: N03 + N_L3 L^2 = 0 at 6.977 m (see magsat paper)
    rollyaw_error_bound_deg: 10.0           # *assumed*: the seed's philosophy, trim and seldom torque
