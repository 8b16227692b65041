# The seed's numbers (Sellappan & Saxena, "Flight Performance and Drift Minimization of Magsat in the Lower
# Atmosphere"; "Eq. N" = its equation N) and the reference sheet's checks on them (MAGSAT_REFERENCE.md, "ref"),
# each with where it is stated and the tolerance within which the project's value is said to agree.
#
# tolerance.kind: abs  -> |project - seed| <= value (in `unit`)
#                 rel  -> |project - seed| / |seed| <= value
#                 factor -> 1/value <= project / seed <= value   ("of the order of")
#                 range  -> seed gives [lo, hi]; project must lie inside [lo - value, hi + value]
#                 sign   -> same sign / sense (value unused)
#                 exact  -> an input of the analysis (reported, not judged)
# `magsat paper` prints one row per entry, in this order.
rows:
  - key: rollyaw_orbit_period_min
    statement: orbit period used for the roll-yaw analysis
    seed: 92.26
    unit: min
    where: seed, Roll-Yaw Axis Results (after Eq. 26); ref "Numbers the seed states"
    tolerance: {name: input, kind: exact, value: 0.0,
                why: "an input; the row reports the date at which the mission replay's mean period reaches it"}

  - key: eq26_nutation_period_s
    statement: roll-yaw characteristic periods (Eq. 26), short (nutation)
    seed: 153.9
    unit: s
    where: seed, after Eq. 26
    tolerance: {name: inertia_rounding, kind: rel, value: 0.006,
                why: "the inertias are *derived* (ref) and Ixx = 20 kg m^2 is quoted to 2 figures; +-0.25 kg m^2 on
                      Ixx moves the nutation period by +-0.6% (it scales as sqrt(Ixx Izz) / h)"}

  - key: eq26_long_period_min
    statement: roll-yaw characteristic periods (Eq. 26), long
    seed: 92.10
    unit: min
    where: seed, after Eq. 26
    tolerance: {name: quoted_digits, kind: abs, value: 0.01,
                why: "quoted to 0.01 min; the long root depends on the orbit rate and Iyy - Izz, not on Ixx"}

  - key: linearized_nutation_period_s
    statement: numerical linearization of the full nonlinear dynamics, nutation period
    seed: 154.05
    unit: s
    where: ref, "Checks already made on these numbers"
    tolerance: {name: quoted_digits, kind: abs, value: 0.01, why: "quoted to 0.01 s"}

  - key: linearized_long_period_min
    statement: numerical linearization of the full nonlinear dynamics, long period
    seed: 92.10
    unit: min
    where: ref, "Checks already made on these numbers"
    tolerance: {name: quoted_digits, kind: abs, value: 0.01, why: "quoted to 0.01 min"}

  - key: pitch_growth_rate_1_s
    statement: pitch alone is gravity-gradient unstable (Izz > Ixx), growth rate
    seed: 1.9e-3
    unit: 1/s
    where: ref, "Checks already made on these numbers"
    tolerance: {name: quoted_digits, kind: rel, value: 0.027, why: "quoted to 2 figures (+-0.05e-3 of 1.9e-3)"}

  - key: psi_star_ratio_percent
    statement: psi* at 350 km vs 300 km, circular orbits (Eq. 14 with Eq. 1)
    seed: 7.03
    unit: "%"
    where: seed, after Eq. 14
    tolerance: {name: unstated_constants, kind: abs, value: 0.03,
                why: "the seed does not state its Earth radius, mu or day length; quoted to 3 figures; the ratio
                      moves by ~0.01 percentage point per 7 km of Earth radius"}

  - key: superrotation_peak_km
    statement: super-rotation peak altitude (Eq. 1)
    seed: 367.0
    unit: km
    where: seed, Thermosphere Model
    tolerance: {name: grid, kind: abs, value: 0.5, why: "the peak sits on a breakpoint of Eq. 1; scanned on a 0.01 km grid"}

  - key: superrotation_top_km
    statement: super-rotation below 413 km (Eq. 1)
    seed: 413.0
    unit: km
    where: seed, Thermosphere Model
    tolerance: {name: fit_breakpoint, kind: abs, value: 5.0,
                why: "413 km is the breakpoint of the piecewise fit; the fit itself crosses Lambda = 1 a few km lower
                      (its pieces are continuous only to 0.003 rev/day)"}

  - key: long_motion_period_days
    statement: long-term pitch-axis motion, counterclockwise, period "of the order of five days"
    seed: 5.0
    unit: days
    where: seed, In-Flight Performance; Conclusions
    tolerance: {name: order_of, kind: factor, value: 2.0, why: "\"of the order of\": within a factor of 2"}

  - key: trim_point_deg
    statement: trim point above NON (4 deg prelaunch simulation, 5 deg flight, "of the order of 6 deg" conclusions)
    seed: [4.0, 6.0]
    unit: deg
    where: seed, In-Flight Performance; Conclusions
    tolerance: {name: seed_spread, kind: range, value: 1.0,
                why: "the seed's own three values span 4-6 deg; agreement if within that spread +-1 deg"}

  - key: trim_boom_eq8_9_m
    statement: trim boom length from Eqs. 8-9, N03 + N_L3 L^2 = 0
    seed: 6.98
    unit: m
    where: ref (Eqs. 8-9 as printed)
    tolerance: {name: printed_digits, kind: abs, value: 0.005, why: "N03 and N_L3 printed to 4 and 3 figures"}

  - key: trim_boom_flight_m
    statement: trim boom length found in flight and simulation
    seed: 4.7
    unit: m
    where: seed, Simulation Results; Conclusions
    tolerance: {name: boom_resolution, kind: abs, value: 0.1,
                why: "\"in the vicinity of 4.7 m\"; the flight survey could not resolve better than ~0.1 m"}

  - key: trim_boom_parabolic_m
    statement: trim boom length from theory (two boom lengths, parabolic law)
    seed: 5.7
    unit: m
    where: seed, Simulation Results (end)
    tolerance: {name: boom_resolution, kind: abs, value: 0.1, why: "quoted to 0.1 m"}

  - key: trim_minimizes_drift
    statement: with the boom at the trim length (zero yaw bias torque) the drift is minimal; off trim the eccentric orbit's density variation drives a net drift
    seed: minimal at trim
    unit: ""
    where: seed, after Eq. 28; Simulation Results (Figs. 8-11); Conclusions
    tolerance: {name: qualitative, kind: sign, value: 0.0,
                why: "a qualitative statement: agreement if the largest distance of the pitch axis from NON at trim is at
                      most half of that with the boom 1.3 m beyond trim (the seed's Fig. 11 setting, 1980-01-22 orbit)"}

  - key: short_motion_sense
    statement: short clockwise motion at about the orbital frequency (gravity-gradient bias torque, products of inertia)
    seed: clockwise
    unit: ""
    where: seed, In-Flight Performance; after Eq. 28; Conclusions
    tolerance: {name: sense, kind: sign, value: 0.0, why: "a sense of rotation"}

  - key: singularity_date
    statement: equilibrium-pitch singularity (aero and gravity-gradient pitch stiffness equal and opposite)
    seed: ["1980-05-07", "1980-05-21"]
    unit: date
    where: seed, Pitch Axis Results (Fig. 6)
    tolerance: {name: decay_model, kind: range, value: 14.0,
                why: "the project's orbit decay is a crude fit (ref: Cd A/m ~ 0.014 to the 225.7-day life, seed
                      density law, no solar-cycle variation); +-14 days on the seed's window"}

  - key: singularity_density_kg_m3
    statement: orbit-averaged density at which P_d |N_J22| = 3 w0^2 (Izz - Ixx)
    seed: 3.9e-11
    unit: kg/m^3
    where: ref, "Checks already made on these numbers"
    tolerance: {name: quoted_digits, kind: rel, value: 0.05,
                why: "quoted to 2 figures at \"~300 km\"; the radius used for w0 and P_d moves it by ~3%"}

  - key: theta_e_before_singularity
    statement: theta_e small positive Dec 1979 - Mar 1980, rising slightly; ~+8 deg at the onset; then large negative
    seed: positive
    unit: ""
    where: seed, In-Flight Performance; Pitch Axis Results
    tolerance: {name: sense, kind: sign, value: 0.0, why: "a sign"}

  - key: sensitivity_density_vs_bias
    statement: errors in density and aero stiffness matter more than errors in the bias torque
    seed: density > bias
    unit: ""
    where: seed, Pitch Axis Results (end)
    tolerance: {name: ordering, kind: sign, value: 0.0, why: "an ordering of sensitivities"}

  - key: eq23_series_vs_quad_deg
    statement: Eq. 23 with the printed 3-term K1 and 2-term K2 series vs the same integral by quadrature
    seed: 0.0
    unit: deg
    where: seed Eqs. 20-25 (project check)
    tolerance: {name: series_truncation, kind: abs, value: 0.01,
                why: "K0 ~ 1.2-1.7: the first omitted terms K0^6/2304 and K0^5/384 are ~0.2-0.4% of K1, K2"}

  - key: closed_form_vs_nonlinear_deg
    statement: closed-form roll-yaw motion (Eqs. 33-37) vs the nonlinear simulation, RMS pitch-axis offset over the first orbit
    seed: 0.0
    unit: deg
    where: seed Eqs. 29-37 (project check; circular orbit, no coil firing, pitch bias at Eq. 23's angle)
    tolerance: {name: gyroscope_approximation, kind: abs, value: 0.5,
                why: "Eqs. 27-28 drop the nutation and the inertia terms (relative size Izz w0 / h_w ~ 10% of the
                      orbital-rate terms, a few % of the motion's amplitude) and set V_d = V_sc; on a ~5 deg motion
                      that is a few tenths of a degree within one orbit"}

  - key: closed_form_beat_period_percent
    statement: period of the slow (counterclockwise) motion, closed form (Eq. 37) vs the nonlinear simulation
    seed: 0.0
    unit: "%"
    where: seed Eq. 37 (project check; same runs)
    tolerance: {name: wind_and_gyroscope, kind: abs, value: 5.0,
                why: "the closed form takes P_d with V_sc^2 (the wind adds ~1-2% to V_d^2 on a 97-deg orbit) and
                      the gyroscope form of Eqs. 27-28; the beat frequency omega_3 - w0 is itself only ~4% of w0,
                      so a 1% error in eps2 is a 1% error in the period"}
