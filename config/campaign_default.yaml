# Example Monte Carlo campaign spec for `magsat campaign config/campaign_default.yaml` (format: docs/CAMPAIGN.md).
# Dispersions are the reference sheet's uncertainties where it gives one, else *assumed* engineering spreads.
campaign:
  name: default
  seed: 19791030                       # campaign seed (launch date); member k's seeds derive from it
  members: 32
  batch_size: 8                        # members per simulate() call / per Dask task
  days: 1.0
  record_every: 60                     # one sample per minute in the stored time series
  dispersions:
    inertia_Ixx_kg_m2: {dist: normal, sigma: 1.0}            # *assumed* 5 % of the derived 20 kg m^2
    inertia_Iyy_kg_m2: {dist: normal, sigma: 6.0}            # *assumed* 2 % of 303.4
    inertia_Izz_kg_m2: {dist: normal, sigma: 6.0}            # *assumed* 2 % of 300
    inertia_Ixz_kg_m2: {dist: uniform, low: -2.0, high: 2.0} # ref: Ixz unknown, -2..+2 kg m^2
    atmosphere_density_scale: {dist: lognormal, sigma_ln: 0.3}   # *assumed*: density model error ~30 %
    atmosphere_superrotation_scale: {dist: uniform, low: 0.5, high: 1.5}  # *assumed*: Lambda - 1 within +-50 %
    trim_boom_length_initial_m: {dist: normal, sigma: 0.05}  # *assumed*: 5 cm knowledge of the trim length
    ir_noise_deg: {dist: uniform, low: 0.03, high: 0.08}     # *assumed* around the 0.05 deg nominal
    gyro_noise_deg_s: {dist: uniform, low: 0.001, high: 0.003}  # *assumed* around 0.002 deg/s
    initial_roll_deg: {dist: normal, mean: 0.0, sigma: 0.5}  # *assumed* attitude at campaign start
    initial_pitch_deg: {dist: normal, mean: 0.0, sigma: 0.5}
    initial_yaw_deg: {dist: normal, mean: 0.0, sigma: 1.0}
