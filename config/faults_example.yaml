# Example fault scenario (docs/FAULTS.md): `magsat sim --faults config/faults_example.yaml`,
# `magsat launch --faults config/faults_example.yaml`. Times in s of simulation time; `for` optional
# (= until the end of the run). Parameter ranges: config/schema.yaml `fault_parameters`.
faults:
  - {at: 600.0, for: 300.0, fault: gyro_bias_step, step_deg_s: 0.02}
  - {at: 1200.0, for: 120.0, fault: dropout, sensor: ir}
  - {at: 1800.0, for: 240.0, fault: ir_interference, pitch_deg: 2.0, roll_deg: 0.5, shape: half_sine}
  - {at: 2400.0, for: 900.0, fault: coil_stuck_on, axis: z, dipole_A_m2: 40.0}
  - {at: 3600.0, for: 600.0, fault: wheel_friction_rise, viscous_Nm_s: 0.001, coulomb_Nm: 0.0005}
  - {at: 4200.0, for: 1800.0, fault: boom_jam}
  - {at: 4800.0, for: 600.0, fault: command_loss}
