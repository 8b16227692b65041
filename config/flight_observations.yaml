# What Magsat did in flight, as the seed paper states it: the observations `magsat reconcile` fits the model to.
#
# Per observation:
#   observable   how the model computes it (magsat_ros/paper/observables.py, the same functions as `magsat paper`'s
#                rows): trim_boom_length_m, long_motion_period_days, trim_point_deg, theta_e_deg, singularity_date,
#                orbital_loop_radius_deg
#   value        the seed's number; [lo, hi] for a range ("small positive", a date window)
#   unit         must be the observable's unit (m, d, deg, date)
#   uncertainty  kind: about     -> "about X": a standard deviation of reconcile_about_fraction_of_digit of one unit of
#                                   the last quoted digit (config/tools.yaml), or `sigma` given explicitly (with `why`);
#                                   `epoch_sigma_days` adds the model's change over that many days (a date "around D")
#                kind: order_of  -> "of the order of X": log-normal, one standard deviation = a factor of
#                                   reconcile_order_of_factor (or `factor` given explicitly)
#                kind: interval  -> inside [lo, hi] costs nothing; outside, the distance over `edge` (the observation's
#                                   unit; days for a date) is the residual
#   epoch        the date whose mean orbit the model is evaluated on (inside the mission, 1979-11-02..1980-06-11)
#   span         the dates the statement refers to (for the record; inside the mission)
#   psi_altitude trim_point_deg only: "mean" (default, the paper's row) or "perigee" (psi* where the drag acts)
#   source       where in the seed the statement is
#
# Probes: observations that were not (or not quantitatively) reported but could have been made; they are never fitted.
# `magsat reconcile` predicts them for every equally good explanation and names the one that would separate them.
# `accuracy` is the assumed measurement standard deviation in the probe's unit.
observations:
  - name: trim_boom_length
    observable: trim_boom_length_m
    value: 4.7
    unit: m
    uncertainty: {kind: about}
    epoch: "1980-01-22"
    span: ["1979-11-20", "1980-04-05"]
    source: "seed, simulation-studies section: a survey of the flight periods of small drift found the boom 'in the vicinity of 4.7 m'; the conclusions keep 'about 4.7 m' as the trim position"
  - name: long_motion_period
    observable: long_motion_period_days
    value: 5.0
    unit: d
    uncertainty: {kind: order_of}
    epoch: "1980-01-22"
    span: ["1979-11-20", "1980-04-05"]
    source: "seed, introduction of the roll-yaw analysis: the counterclockwise periodic motion 'of the order of five days' seen during the nominal mission phase; the conclusions speak of the 'four to five day elliptical motion'"
  - name: trim_point
    observable: trim_point_deg
    value: 5
    unit: deg
    uncertainty: {kind: about}
    epoch: "1980-01-22"
    span: ["1979-11-20", "1980-04-05"]
    source: "seed, introduction of the roll-yaw analysis: the motion about 'a point about 5 deg above NON' in flight (the prelaunch simulation gave about 4 deg, the conclusions 'of the order of 6 deg')"
  - name: theta_e_early
    observable: theta_e_deg
    value: [0.0, 2.0]
    unit: deg
    uncertainty: {kind: interval, edge: 0.1,
                  why: "'small, positive' against the ~8 deg of the onset: [0, 2] deg; the edge is the pitch-bias knowledge of ~0.1 deg (the IR scanner's bias class in the effect library)"}
    epoch: "1980-01-22"
    span: ["1979-11-20", "1980-03-31"]
    source: "seed, pitch-equilibrium section: during the first few months the pitch bias angle was 'small, positive, and did not appear to change much'"
  - name: theta_e_onset
    observable: theta_e_deg
    value: 8
    unit: deg
    uncertainty: {kind: about, epoch_sigma_days: 1.0}
    epoch: "1980-05-08"
    span: ["1980-05-07", "1980-05-09"]
    source: "seed, pitch-equilibrium section: at the onset of the two weeks without an equilibrium (starting 'around May 8, 1980') the spacecraft 'had to be pitched positively to about 8 deg'"
  - name: singularity
    observable: singularity_date
    value: ["1980-05-07", "1980-05-21"]
    unit: date
    uncertainty: {kind: interval, edge: 1.0,
                  why: "the seed's window of the discontinuity; a day's softness for 'around May 8' and 'about two weeks'"}
    epoch: "1980-05-14"
    span: ["1980-05-07", "1980-05-21"]
    source: "seed, pitch-equilibrium section and Fig. 6 discussion: no pitch angle in equilibrium for about two weeks from around May 8; the discontinuity during May 7 to May 21, 1980"

probes:
  - name: loop_boom_plus_1_3m
    observable: orbital_loop_radius_deg
    boom_offset_m: 1.3
    unit: deg
    accuracy: 0.33
    epoch: "1980-01-22"
    source: "the seed's Fig. 11 setting (boom 1.3 m beyond trim on the 1980-01-22 orbit); accuracy: the 'intermediate' attitude of ~20 arcmin (reference sheet)"
  - name: loop_boom_minus_1_3m
    observable: orbital_loop_radius_deg
    boom_offset_m: -1.3
    unit: deg
    accuracy: 0.33
    epoch: "1980-01-22"
    source: "a boom step 1.3 m inside trim on the same orbit (a root offset and a changed N03 differ in the curvature in L); accuracy as above"
  - name: trim_point_march
    observable: trim_point_deg
    unit: deg
    accuracy: 0.5
    epoch: "1980-03-13"
    source: "the trim point two months later, lower (the super-rotation ratio depends on height, a density scale does not); accuracy as the flight's 'about 5 deg'"
  - name: trim_point_psi_at_perigee
    observable: trim_point_deg
    psi_altitude: perigee
    unit: deg
    accuracy: 0.5
    epoch: "1980-01-22"
    source: "the flight's trim point as the model gives it with the wind angle psi* taken at perigee, where the drag acts (the paper's row takes it at the mean altitude, where Eq. 1 sub-rotates); accuracy as 'about 5 deg'"
  - name: long_period_march
    observable: long_motion_period_days
    unit: d
    accuracy: 0.5
    epoch: "1980-03-13"
    source: "the slow period on the 1980-03-13 orbit; *assumed* accuracy half a day (one slow cycle timed over a few cycles)"
  - name: theta_e_december
    observable: theta_e_deg
    unit: deg
    accuracy: 0.1
    epoch: "1979-12-16"
    source: "the pitch bias in December 1979 (a gravity-gradient bias from Ixz is constant, an aerodynamic one follows density); accuracy: the pitch-bias knowledge of ~0.1 deg"
  - name: theta_e_after_singularity
    observable: theta_e_deg
    unit: deg
    accuracy: 0.5
    epoch: "1980-05-28"
    source: "the large negative pitch bias after the singularity (seed: 'a large negative value after which it reduced in magnitude'); accuracy as 'about 8 deg'"
