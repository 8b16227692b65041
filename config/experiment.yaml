# `magsat diagnose BAG --propose-experiment`: the ground-command sequences tried when the verdict is "ambiguous
# between X and Y". Every value is a ground command of the flight logic and is range-checked like one
# (config/schema.yaml: boom [0, trim_boom_length_max_m], pitch_bias_deg [-20, 20], dump_band_rpm [10, 1000],
# rollyaw_error_bound_deg [0.1, 30]); the operating envelope below is narrower and *assumed*.
experiment:
  segments: 3                  # the new flight's training span is cut into this many segments (whole diagnoser arcs);
                               # a plan changes settings only at segment starts
  command_delay_s: 60.0        # a segment's commands go out this long after its first arc starts (one bin), so the
                               # diagnoser's arc restarts see the boom settled at every arc start (boom 0.01 m/s)
  boom_envelope_m: [2.0, 10.0] # *assumed*: boom lengths an operator would fly for a test (trim 4.7-7 m); inside
                               # the flight logic's [0, 12] m
  boom_steps_m: [-2.0, -1.0, -0.5, -0.25, 0.25, 0.5, 1.0, 2.0]   # single steps from the current length, held
  boom_staircases_m: [[0.5, -0.5], [-0.5, 0.5], [1.0, -1.0], [-1.0, 1.0], [2.0, -2.0]]   # two steps (segments 2, 3)
  pitch_bias_steps_deg: [-5.0, 5.0]   # *assumed*: a pitch-bias test within the seed's few-degree operations
  rollyaw_bound_test_deg: 2.0  # the power-on bound: coil roll-yaw corrections come back (more firings)
  dump_band_test_rpm: 50.0     # a narrower momentum-dump band: more dumps (coil firings)
  coils_off_test: true         # coils disabled for one segment, enabled again after it
  excursion_max_deg: 5.0       # *assumed*: a plan's predicted roll and yaw (either hypothesis) must stay within this,
                               # half the flight's 10 deg roll-yaw coil bound, so that noise cannot add firings (or
                               # within holding every setting's own excursion, where that is larger); a plan that
                               # fires coils where holding every setting does not is not admissible either
  default_days: [0.5, 2.0]     # new flight span: the old flight's, clipped to this range (--experiment-days sets it)
  runners_up: 3                # runner-up plans printed after the winner
