# Valid range of every parameter in magsat.yaml: [min, max] (inclusive) for numbers, a list of choices for
# strings, "bool" for booleans, [n, min, max] under "arrays" for fixed-length number lists. Loading checks
# every key against this file and names the bad key, its unit and the range. Ground commands use the same
# ranges (the flight logic refuses anything outside them).
numbers:
  # ros engineer: graph timing
  lockstep_retry_s: [0.01, 60.0]
  graph_wait_s: [1.0, 600.0]
  mass_kg: [50.0, 500.0]
  body_height_m: [0.1, 10.0]
  panel_tip_to_tip_m: [0.1, 20.0]
  inertia_Ixx_kg_m2: [1.0, 5000.0]
  inertia_Iyy_kg_m2: [1.0, 5000.0]
  inertia_Izz_kg_m2: [1.0, 5000.0]
  inertia_Ixy_kg_m2: [-50.0, 50.0]
  inertia_Ixz_kg_m2: [-50.0, 50.0]
  inertia_Iyz_kg_m2: [-50.0, 50.0]
  wheel_inertia_kg_m2: [0.001, 1.0]
  wheel_speed_nominal_rpm: [100.0, 6000.0]
  wheel_speed_max_rpm: [100.0, 10000.0]
  wheel_torque_max_Nm: [0.0001, 1.0]
  wheel_friction_viscous_Nm_s: [0.0, 0.01]
  coil_dipole_max_x_A_m2: [0.0, 200.0]
  coil_dipole_max_y_A_m2: [0.0, 200.0]
  coil_dipole_max_z_A_m2: [0.0, 200.0]
  residual_dipole_x_A_m2: [-20.0, 20.0]
  residual_dipole_y_A_m2: [-20.0, 20.0]
  residual_dipole_z_A_m2: [-20.0, 20.0]
  trim_boom_length_initial_m: [0.0, 12.0]
  trim_boom_length_max_m: [0.0, 12.0]
  trim_boom_diameter_m: [0.001, 0.1]
  trim_boom_rate_m_s: [0.0001, 1.0]
  magnetometer_boom_length_m: [0.0, 20.0]
  aero_sigma_n: [0.0, 1.0]
  aero_sigma_t: [0.0, 1.0]
  aero_reference_density_kg_m3: [1.0e-15, 1.0e-8]
  aero_reference_speed_m_s: [1000.0, 12000.0]
  atmosphere_density_k_kg_m3: [1.0e-12, 1.0e-6]
  atmosphere_scale_height_km: [10.0, 200.0]
  atmosphere_density_scale: [0.1, 10.0]
  orbit_perigee_altitude_km: [150.0, 2000.0]
  orbit_apogee_altitude_km: [150.0, 2000.0]
  orbit_inclination_deg: [0.0, 180.0]
  orbit_raan_deg: [0.0, 360.0]
  orbit_arg_perigee_deg: [0.0, 360.0]
  orbit_mean_anomaly_deg: [0.0, 360.0]
  orbit_cd_area_over_mass_m2_kg: [0.0, 1.0]
  earth_radius_km: [6300.0, 6400.0]
  earth_mu_km3_s2: [398000.0, 399000.0]
  earth_j2: [0.0, 0.01]
  earth_rate_rad_s: [7.0e-5, 7.5e-5]
  magnetic_table_step_s: [1.0, 600.0]
  dipole_g10_nT: [-40000.0, 40000.0]
  dipole_g11_nT: [-40000.0, 40000.0]
  dipole_h11_nT: [-40000.0, 40000.0]
  ir_noise_deg: [0.0, 5.0]
  ir_roll_bias_deg: [-5.0, 5.0]
  ir_pitch_bias_deg: [-5.0, 5.0]
  ir_quantization_deg: [0.0, 1.0]
  ir_update_rate_hz: [0.1, 100.0]
  gyro_noise_deg_s: [0.0, 1.0]
  gyro_bias_deg_s: [-1.0, 1.0]
  gyro_update_rate_hz: [0.1, 200.0]
  tach_quantization_rpm: [0.0, 100.0]
  attitude_definitive_noise_arcsec: [0.0, 3600.0]
  control_period_s: [0.01, 60.0]
  pitch_loop_natural_frequency_rad_s: [0.0001, 1.0]
  pitch_loop_damping: [0.1, 10.0]
  pitch_bias_deg: [-20.0, 20.0]
  dump_band_rpm: [10.0, 1000.0]
  dump_stop_fraction: [0.0, 1.0]
  dump_gain_1_s: [0.0, 1.0]
  rollyaw_error_bound_deg: [0.1, 30.0]
  rollyaw_equator_window_deg: [1.0, 45.0]
  rollyaw_pole_window_deg: [1.0, 45.0]
  lockstep_timeout_s: [0.1, 600.0]
  end_linger_s: [0.0, 60.0]
  restart_max_per_node: [0, 1000]            # restart engineer: magsat launch --restart
  restart_match_timeout_s: [0.0, 600.0]      # restart engineer
  restart_settle_s: [0.0, 60.0]              # restart engineer
  restart_lockstep_timeout_s: [0.1, 3600.0]  # restart engineer
  recorder_settle_s: [0.0, 60.0]
  start_match_timeout_s: [0.0, 600.0]
  initial_roll_deg: [-90.0, 90.0]
  initial_pitch_deg: [-90.0, 90.0]
  initial_yaw_deg: [-180.0, 180.0]
  atmosphere_superrotation_scale: [0.0, 3.0]
  aero_force_cd_area_m2: [0.0, 50.0]
  com_offset_x_m: [-0.5, 0.5]
  com_offset_y_m: [-0.5, 0.5]
  com_offset_z_m: [-0.5, 0.5]
  aero_boom_linear_m2: [-1.0, 1.0]
  aero_boom_root_offset_m: [-3.0, 3.0]
  coil_gain_error_fraction: [-0.9, 0.9]
  wheel_friction_coulomb_Nm: [0.0, 0.01]
  srp_area_m2: [0.0, 50.0]
  srp_reflectivity: [0.0, 1.0]
  srp_cp_offset_x_m: [-2.0, 2.0]
  srp_cp_offset_y_m: [-2.0, 2.0]
  srp_cp_offset_z_m: [-2.0, 2.0]
  solar_pressure_N_m2: [0.0, 1.0e-4]
  # env engineer
  orbit_reentry_altitude_km: [80.0, 300.0]
  earth_flattening: [0.0, 0.01]
  atmosphere_nrlmsis_table_step_s: [0.1, 600.0]
  magnetic_reference_radius_km: [6300.0, 6400.0]
  aero_panel_chord_m: [0.01, 5.0]
  aero_panel_centre_x_m: [-5.0, 5.0]
  aero_mag_boom_diameter_m: [0.001, 0.5]
  aero_mag_platform_size_m: [0.0, 2.0]
  aero_fit_max_angle_deg: [0.1, 30.0]
  # bags (issue 4)
  bag_flush_period_s: [0.01, 3600.0]
  bag_discovery_period_s: [0.01, 60.0]
  bag_batch_period_s: [0.0, 0.1]
  bag_clock_settle_s: [0.0, 60.0]
  bag_replay_match_timeout_s: [0.1, 600.0]
  bag_substitute_tolerance: [0.0, 1.0e+6]
  bag_substitute_command_settle_s: [0.0, 10.0]
  # paper engineer
  paper_rollyaw_orbit_period_min: [80.0, 120.0]
  paper_wheel_momentum_ref_Nms: [0.1, 20.0]
  paper_trace_days: [0.05, 30.0]
  paper_jacobian_step: [1.0e-9, 1.0e-3]
  paper_Ixz_figures_kg_m2: [-10.0, 10.0]
  rollyaw_min_authority_ratio: [0.0, 100.0]   # engine
  # campaign engineer
  campaign_probe_duration_s: [1.0, 86400.0]
  campaign_dask_connect_timeout_s: [0.1, 3600.0]
  # diagnosis (owner: diagnosis): truth-only out-of-library effects
  boom_thermal_bend_cp_shift_m: [-0.5, 0.5]
  boom_thermal_time_constant_s: [10.0, 86400.0]
  boom_thermal_update_s: [1.0, 3600.0]
  ir_sun_interference_roll_deg: [-30.0, 30.0]
  ir_sun_interference_pitch_deg: [-30.0, 30.0]
  ir_sun_interference_duration_s: [1.0, 3600.0]
  ir_sun_limb_offset_deg: [-180.0, 180.0]
integers:
  # ros engineer: telemetry decimation
  telemetry_every_n_steps: [1, 100000]
  fsw_status_every_n_steps: [1, 100000]
  seed: [0, 4294967295]
  dynamics_substeps: [1, 1000]
  # bags (issue 4)
  bag_chunk_size_bytes: [1024, 1073741824]
  bag_subscription_depth: [1, 100000]
  # paper engineer
  paper_sim_record_every: [1, 3600]
arrays:
  aero_N0_m3: [3, -10.0, 10.0]
  aero_NL_m: [3, -1.0, 1.0]
  aero_NJ_m3_rad: [9, -10.0, 10.0]
  king_hele_breaks_km: [3, 0.0, 3000.0]
  king_hele_c0_rev_day: [3, -10.0, 10.0]
  king_hele_c1_rev_day_km: [3, -1.0, 1.0]
  # env engineer
  aero_body_size_m: [3, 0.01, 10.0]
  aero_body_centre_m: [3, -5.0, 5.0]
  aero_trim_boom_root_m: [3, -5.0, 5.0]
  aero_fit_boom_lengths_m: [5, 0.0, 12.0]
  # paper engineer
  paper_Ixz_sweep_kg_m2: [5, -10.0, 10.0]
  paper_trace_boom_offsets_m: [4, -12.0, 12.0]
choices:
  aero_model: [coefficient, panel]
  atmosphere_density_model: [exponential, nrlmsis]
  atmosphere_rotation_model: [king_hele, corotating]
  magnetic_model: [igrf, dipole]
  fsw_mode: [mission, pitch_only, standby]
booleans: [orbit_j2_enabled, orbit_drag_decay_enabled, coils_enabled, gravity_gradient_enabled, aero_enabled,
           magnetic_torque_enabled, srp_enabled, lockstep_sched_batch]
strings:
  epoch_utc: iso8601_utc
  paper_reentry_utc: iso8601_utc
# campaign engineer: valid ranges of simulate()'s non-config member overrides (dispersions may draw them)
campaign_member_overrides:
  boom_length_cmd_m: [0.0, 12.0]          # trim boom length command (capped at trim_boom_length_max_m)
  srp_scale: [0.0, 10.0]                  # multiplier on the SRP torque
  wheel_speed_initial_rpm: [0.0, 10000.0] # wheel speed relative to the body at t = 0
# faults engineer: valid ranges of the fault catalogue's parameters (core/faults.py, docs/FAULTS.md);
# [min, max] for numbers, a list for choices. `at` and `for` (s) must be >= 0 and within fault_time_max_s.
fault_parameters:
  fault_time_max_s: [0.0, 34560000.0]     # 400 days, simulate()'s longest run
  coil_stuck_on:
    axis: [x, y, z]
    dipole_A_m2: [-200.0, 200.0]          # stuck dipole (coil_dipole_max_* upper range)
  coil_stuck_off:
    axis: [x, y, z]
  gyro_bias_step:
    step_deg_s: [-1.0, 1.0]               # added to gyro_bias_deg_s (its own range)
  gyro_drift:
    rate_deg_s_per_s: [-0.001, 0.001]     # bias ramp from the fault start
  ir_bias:
    roll_deg: [-5.0, 5.0]                 # added to ir_roll_bias_deg / ir_pitch_bias_deg (their range)
    pitch_deg: [-5.0, 5.0]
  dropout:
    sensor: [ir, gyro, tach]
  ir_interference:
    roll_deg: [-30.0, 30.0]               # Sun/Moon in the scanner's field of view: peak of the spike
    pitch_deg: [-30.0, 30.0]
    shape: [square, triangle, half_sine]
  wheel_friction_rise:
    viscous_Nm_s: [0.0, 0.01]             # added to wheel_friction_viscous_Nm_s / _coulomb_Nm (their range)
    coulomb_Nm: [0.0, 0.01]
  wheel_stuck: {}
  boom_jam: {}
  command_loss: {}
  command_delay:
    delay_s: [0.0, 86400.0]
  node_restart:
    node: [plant, fsw, ir_scanner, gyro, ground]
