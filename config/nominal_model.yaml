# The "prelaunch" nominal model the gap diagnoser compares flight data with (issue "Diagnose the sim-to-real gap").
# A parameter file in ROS 2 form that overrides config/magsat.yaml: keys not listed here take magsat.yaml's value.
# Every effect of config/effects.yaml is off here. `magsat flight` builds its truth from this file plus the named
# effects (and a finer numerical resolution), so a flight with no effect named is a true null.
/**:
  ros__parameters:
    # Co-rotating atmosphere. Written as King-Hele's law with zero super-rotation scale, which is Lambda = 1 at every
    # height (Lambda = 1 + scale * (Lambda_KingHele(h) - 1), config/magsat.yaml), so that the super-rotation effect is
    # a continuous parameter the batch simulator can vary per member.
    atmosphere_rotation_model: "king_hele"
    atmosphere_superrotation_scale: 0.0
    atmosphere_density_model: "exponential"   # seed Eq. 2
    atmosphere_density_scale: 1.0
    aero_model: "coefficient"                 # seed Eqs. 4-14
    magnetic_model: "dipole"                  # tilted dipole, IGRF-13 1980 degree-1 terms
    srp_enabled: false
    inertia_Ixz_kg_m2: 0.0
    aero_boom_linear_m2: 0.0
    aero_boom_root_offset_m: 0.0
    com_offset_x_m: 0.0
    com_offset_y_m: 0.0
    com_offset_z_m: 0.0
    residual_dipole_x_A_m2: 0.0
    residual_dipole_y_A_m2: 0.0
    residual_dipole_z_A_m2: 0.0
    coil_gain_error_fraction: 0.0
    ir_roll_bias_deg: 0.0
    ir_pitch_bias_deg: 0.0
    gyro_bias_deg_s: 0.0
    wheel_friction_coulomb_Nm: 0.0
    wheel_friction_viscous_Nm_s: 0.0
