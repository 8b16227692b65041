"""Basilisk (AVS Lab, CU Boulder; PyPI `bsk`) as an outside reference: a rigid hub in a point-mass Earth field
with Basilisk's GravityGradientEffector and its default RK4 integrator.

Used by `magsat bench core` (speed, side by side) and by the tests that check our rigid body and gravity
gradient against it. Basilisk is optional (requirements-bsk.txt): `available()` says whether it imports.
"""
from __future__ import annotations

from typing import Any, NamedTuple, Sequence

import numpy as np

__all__ = ["available", "GravityGradientScene", "gravity_gradient_scene"]


def available() -> bool:
    try:
        from Basilisk.simulation import GravityGradientEffector, gravityEffector, spacecraft  # noqa: F401
        from Basilisk.utilities import SimulationBaseClass, macros  # noqa: F401
    except Exception:          # not installed, or its optional imports fail
        return False
    return True


class GravityGradientScene(NamedTuple):
    sim: Any          # SimulationBaseClass.SimBaseClass; add recorders to task "task", then run()
    spacecraft: Any   # spacecraft.Spacecraft (scStateOutMsg)
    gravity_gradient: Any  # GravityGradientEffector (gravityGradientOutMsg)

    def initialize(self, seconds: float) -> None:
        """Initialize the models and set the stop time (call after adding recorders)."""
        from Basilisk.utilities import macros

        self.sim.InitializeSimulation()
        self.sim.ConfigureStopTime(macros.sec2nano(float(seconds)))

    def run(self, seconds: float) -> None:
        self.initialize(seconds)
        self.sim.ExecuteSimulation()


def gravity_gradient_scene(mu_m3_s2: float, radius_m: float, mass_kg: float, inertia_B_kg_m2: np.ndarray,
                           r0_N_m: Sequence[float], v0_N_m_s: Sequence[float], sigma0_BN: Sequence[float],
                           omega0_BN_B_rad_s: Sequence[float], step_s: float = 1.0) -> GravityGradientScene:
    """Build (not run) the scene: hub of `mass_kg` and inertia about its centre of mass (B), initial MRP
    `sigma0_BN` and body rate, orbit state in N; Earth as the central point mass `mu_m3_s2`."""
    from Basilisk.simulation import GravityGradientEffector, gravityEffector, spacecraft
    from Basilisk.utilities import SimulationBaseClass, macros

    sim = SimulationBaseClass.SimBaseClass()
    proc = sim.CreateNewProcess("proc")
    proc.addTask(sim.CreateNewTask("task", macros.sec2nano(float(step_s))))
    sc = spacecraft.Spacecraft()
    sc.ModelTag = "magsat"
    sc.hub.mHub = float(mass_kg)
    sc.hub.IHubPntBc_B = np.asarray(inertia_B_kg_m2, dtype=float).tolist()
    sim.AddModelToTask("task", sc)
    earth = gravityEffector.GravBodyData()       # set up directly: the gravity-body helper needs `pooch`
    earth.planetName = "earth_planet_data"
    earth.mu = float(mu_m3_s2)
    earth.radEquator = float(radius_m)
    earth.isCentralBody = True
    sc.gravField.gravBodies = spacecraft.GravBodyVector([earth])
    gg = GravityGradientEffector.GravityGradientEffector()
    gg.ModelTag = "gravityGradient"
    gg.addPlanetName(earth.planetName)
    sc.addDynamicEffector(gg)
    sim.AddModelToTask("task", gg)
    sc.hub.r_CN_NInit = [[float(c)] for c in r0_N_m]
    sc.hub.v_CN_NInit = [[float(c)] for c in v0_N_m_s]
    sc.hub.sigma_BNInit = [[float(c)] for c in sigma0_BN]
    sc.hub.omega_BN_BInit = [[float(c)] for c in omega0_BN_B_rad_s]
    return GravityGradientScene(sim, sc, gg)
