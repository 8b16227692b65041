"""Compile the numba kernels into their on-disk caches (run by the install step: ``python -m magsat_ros.sim.warm``).

Without it the first process that steps the physics compiles them (the plant node spent most of a minute of
CPU before its first step on a fresh install). This runs every kernel a node or the simulator uses once on a
tiny case: the plant stepped one control period at a time (plant node), the sensor and flight-logic kernels
(sensor and fsw nodes), the ephemeris, the torque telemetry, and the batch simulator with both batch kernels.
``python -m magsat_ros.sim.warm --json`` prints the seconds it took.
"""
from __future__ import annotations

import json
import sys
import time

import numpy as np

__all__ = ["warm"]


def warm() -> dict[str, float]:
    t0 = time.perf_counter()
    from ..core.dynamics import delivered_dipole_B, external_torque_B
    from ..core.flight_logic import FlightLogic
    from ..core.params import load_params
    from ..core.sensors import NoiseStream, measure
    from ..core.frames import dcm_ON
    from .batch import simulate, use_kernel
    from .plant import Plant

    p = load_params()
    plant = Plant(p, seed=0)
    fl = FlightLogic(p)
    for _ in range(3):
        m = plant.measure()
        act = fl.step(plant.time_s, m.reshape(1, -1), plant.ephemeris().reshape(1, -1))[0]
        plant.step(act)
    plant.truth()
    row = plant._rows()[0]
    mb = delivered_dipole_B(np.zeros(3), plant.pv)
    external_torque_B(plant.x, row, mb, plant.pv, plant.geom)
    hold = np.zeros(4)
    measure(plant.x, dcm_ON(row[0:3].copy(), row[3:6].copy()), np.ascontiguousarray(NoiseStream(0).chunk(0)[0]),
            plant.sp, 0, hold)
    for kernel, seeds in (("scalar", [0]), ("soa", [0, 1])):
        with use_kernel(kernel):
            simulate(p, 4.0 / 86400.0, seeds=seeds, record_every=1)
    return {"warm_s": time.perf_counter() - t0}


def main() -> int:
    rep = warm()
    if "--json" in sys.argv[1:]:
        print(json.dumps(rep))
    else:
        print(f"numba kernels compiled into their caches in {rep['warm_s']:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
