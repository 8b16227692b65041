# Generated from config/schema.yaml by `magsat params --write`: change the schema, not this file
# (the test suite checks that the two agree). Every key's unit, valid range, source and users are in
# config/schema.yaml and docs/PARAMETERS.md; a scenario file holds only the keys it changes.
# Settings of the tools (no node declares these): the launcher, bag tooling, paper, campaign, diagnosis.
# Read with config/magsat.yaml by every command that loads the full model (core.params.load_params).
/**:
  ros__parameters:
    # -------------------- spacecraft
    mass_kg: 179.88                             # kg; seed: seed (other sources 158, 165, 181 kg)
    body_height_m: 1.55                         # m; seed: seed
    # -------------------- sensors
    attitude_definitive_noise_arcsec: 20.0      # arcsec; reference: ref: star-camera definitive attitude, 1 sigma
    # -------------------- simulation and graph
    lockstep_sched_batch: true                  # -; measured: measured (magsat bench ros): the launcher runs a lockstep graph's processes under Linux SCHED_BATCH (no wake-up preemption: a publisher finishes its burst of messages before the woken readers run); +6-15 % cycles/s here; false = default policy
    # -------------------- bags: recorder and replay
    bag_replay_match_timeout_s: 5.0             # s; setting: replay waits this long for subscribers/fsw before giving up
    bag_substitute_tolerance: 0.0               # channel unit; setting: |live - recorded| above this (channel's unit) is a divergence; 0 = bit-exact fsw
    bag_substitute_command_settle_s: 0.1        # s; setting: wall time the substitution lets pass after replaying a ground command
    # -------------------- Foxglove bridge
    foxglove_port: 8765                         # -; setting: TCP port of the Foxglove WebSocket server (magsat launch --foxglove [PORT]); 8765 is Foxglove's customary default
    foxglove_host: "127.0.0.1"                  # -; setting: address the server binds (--foxglove-host): loopback by default; 0.0.0.0 or :: serve every interface
    foxglove_discovery_period_s: 0.5            # s; setting: how often the bridge looks for new graph topics to advertise and for client subscriptions to follow
    foxglove_subscription_depth: 100            # messages; setting: KEEP_LAST depth of the bridge's best-effort subscriptions to the rare streams (events, statuses, ground commands; a per-step stream has depth 1, its newest sample)
    foxglove_batch_period_s: 0.033              # s; assumed: *assumed*: the bridge sleeps this long after draining its queues (one wake-up per batch, the newest sample of each per-step stream taken once: ~30 Hz, a screen's frame rate)
    foxglove_max_rate_hz: 30.0                  # Hz; assumed: *assumed*: at most this many messages a wall second per Foxglove channel (a screen shows ~30 frames/s; a lockstep graph steps at ~1,000/s); 0 forwards every message
    foxglove_backlog_messages: 1024             # messages; setting: messages queued per client before the oldest is dropped (foxglove-sdk's message_backlog_size; its default)
    # -------------------- paper reproduction (`magsat paper`)
    paper_rollyaw_orbit_period_min: 92.26       # min; seed: seed: orbit period used for the roll-yaw analysis (Eq. 26)
    paper_wheel_momentum_ref_Nms: 3.0           # N m s; reference: ref: wheel momentum 3.0 N m s (the configured wheel gives J_w x 1500 rpm)
    paper_Ixz_sweep_kg_m2: [-2.0, -1.0, -0.5, 0.0, 1.0]# kg m^2; reference: ref: Ixz unknown, sweep -2..+2 (Fig. 6 family)
    paper_trace_days: 5.0                       # d; seed: seed Figs. 10-11: five days
    paper_trace_boom_offsets_m: [0.0, 0.09, 1.3, 1.8]# m; seed: seed Figs. 8-11: trim, +9 cm, +1.3 m, +1.8 m
    paper_jacobian_step: 1.0e-06                # 1; setting: relative central-difference step, numerical linearization
    paper_sim_record_every: 30                  # steps; setting: record every N control steps in the paper's simulations
    paper_reentry_utc: "1980-06-11T07:20:00"    # -; reference: ref: reentry 1980-06-11 ~07:20 UT (EOS 61(30) 1980); the mission replay's Cd A/m is calibrated to it for Fig. 6 and the singularity date
    paper_Ixz_figures_kg_m2: -1.0               # kg m^2; assumed: *assumed*, inside the ref's -2..+2 sweep: any Ixz < -0.79 kg m^2 gives the seed's Fig. 6 signs (theta_e > 0 before May 1980, < 0 after)
    # -------------------- campaign
    campaign_probe_duration_s: 600.0            # s; assumed: *assumed*: a run this long must change (bitwise) between the smallest and largest draw of each dispersed key
    campaign_dask_connect_timeout_s: 10.0       # s; assumed: *assumed*: --scheduler gives up connecting after this long
    # -------------------- truth-only effects outside the diagnoser's effect library (headless simulator and `magsat flight`)
    boom_thermal_bend_cp_shift_m: 0.0           # m; assumed: *assumed* 0 (off): shift of the trim boom's aero centre of pressure (body x, z) per unit Sun component across the boom (thermal bend away from the Sun)
    boom_thermal_time_constant_s: 600.0         # s; assumed: *assumed*: thermal lag of the bend (thin-walled STEM boom, ~10 min)
    boom_thermal_update_s: 60.0                 # s; assumed: *assumed*: the bend is updated this often (piecewise constant in between)
    ir_sun_interference_roll_deg: 0.0           # deg; assumed: *assumed* 0 (off): peak Sun spike in the sensed IR roll, once per orbit
    ir_sun_interference_pitch_deg: 0.0          # deg; assumed: *assumed* 0 (off): peak Sun spike in the sensed IR pitch, once per orbit
    ir_sun_interference_duration_s: 120.0       # s; assumed: *assumed*: time the Sun takes to cross the scanner's field of view
    ir_sun_limb_offset_deg: 0.0                 # deg; assumed: *assumed* 0: the scanner sees the Sun when the Sun's direction in the orbit plane is this far ahead of the leading Earth limb (0 = on the limb)
    # -------------------- mission in the loop (`magsat launch --composed --mission`)
    mission_checkpoint_period_s: 86400.0        # s; setting: `magsat launch --composed --mission --record BAG`: the loop's whole state is saved into BAG every this many sim s (one simulated day), so `--resume BAG` goes on from the last one
    # -------------------- restart (`magsat launch --restart`)
    restart_max_per_node: 5                     # restarts; assumed: *assumed*: --restart gives up on a node (the run stops, naming it) after this many restarts of it
    restart_lockstep_timeout_s: 120.0           # s; assumed: *assumed*: the plant's lockstep timeout under --restart (a respawn needs interpreter, kernels, discovery and the match wait: 4-10 s measured here, more under load)
    # -------------------- flight reconciliation (`magsat reconcile`)
    reconcile_order_of_factor: 1.5              # 1; assumed: *assumed*: a value the seed states as "of the order of X" is X within a factor band of this size (one standard deviation in log space): 5 days -> 3.3-7.5 days, which keeps the seed's "four to five day" conclusion within the band and excludes the neighbouring order (1-2 days, 10 days)
    reconcile_about_fraction_of_digit: 0.5      # 1; assumed: *assumed*: a value the seed states as "about X" has a standard deviation of this fraction of one unit of X's last quoted digit (4.7 m -> 0.05 m, 5 deg -> 0.5 deg)
    reconcile_confidence_level: 0.95            # 1; setting: a parameter set is admissible when its chi^2 is below the chi^2 quantile at this level for as many degrees of freedom as observations; profile intervals use chi^2_min + the 1-degree-of-freedom quantile
    reconcile_profile_points: 13                # points; setting: grid points per parameter of the profile likelihood, evenly spread over the parameter's prior
    reconcile_separation_sigma: 3.0             # 1; setting: a candidate observation separates two explanations when their predictions differ by at least this many of its accuracies
    reconcile_max_nfev: 400                     # evaluations; setting: scipy least_squares evaluations per fit (each evaluation is one pass of the closed-form observables)
    reconcile_closed_loop_days: 8.0             # d; setting: span of each closed-loop run of `magsat reconcile --closed-loop`: two slow cycles at the flight's 'of the order of five days', four at the nominal model's 1.9 days
    reconcile_closed_loop_iterations: 4         # iterations; setting: at most this many closed-loop flights of the fit's point (defect correction: closed-loop minus closed-form value added to the closed form, refit, fly again)
    reconcile_closed_loop_tolerance_sigma: 0.1  # 1; setting: the defect correction has converged when no closed-loop observation's correction moved by more than this many of its uncertainties
    reconcile_starts: 6                         # starts; setting: extra starting points (scrambled Sobol, seeded) of the joint fit inside the prior box, beside the nominal values; the best is kept (Eq. 23's pole makes the fit multimodal)
    reconcile_profile_max_nfev: 60              # evaluations; setting: scipy least_squares evaluations per profile point (warm-started from the neighbouring point)
    reconcile_mission_start_utc: "1979-11-02T00:00:00"# -; assumed: *assumed*: first day of attitude data an observation may refer to (launch 1979-10-30 plus the first days of acquisition)
    reconcile_mission_end_utc: "1980-06-11T23:59:59"# -; reference: ref: reentry 1980-06-11 (EOS 61(30) 1980); no observation after that day
    reconcile_prior_aero_N03_m3: [0.0, 1.15]    # m^3; assumed: *assumed*: the yaw bias coefficient N03 (seed Eq. 8, printed 0.7593) between the panel model's -0.02 (Eq. 3, no shadowing) and 1.5 x the printed value: the seed attributes it to shadowing, gas-surface interaction and the mass centre, none of them known
    reconcile_prior_aero_NL3_m: [-0.0187, -0.0125]# m; assumed: *assumed*: the boom's yaw coefficient N_L3 (seed Eq. 9, printed -0.0156) within +-20 %: a 1.3-cm cylinder's free-molecular drag is well known (the panel model gives -0.0141)
    reconcile_prior_aero_NJ33_m3_rad: [-1.6, -0.44]# m^3/rad; assumed: *assumed*: the aerodynamic yaw stiffness N_J33 (seed Eq. 10, printed -0.8827) between half the printed value and the panel model's -1.51 (Eq. 3, no shadowing)
