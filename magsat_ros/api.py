"""The public Python API of magsat_ros: the documented entry points, ROS-free, one import away.

    from magsat_ros.api import simulate, load_params, load_bag, flight, diagnose, campaign, paper

Each function is the library call behind one `magsat` command (same arguments, same results, no printing):

* :func:`simulate` - the headless closed-loop simulator (`magsat sim`), a :class:`SimResult`;
* :func:`load_bag` - a rosbag2 MCAP bag as ``{topic: {field: array}}``;
* :func:`flight` - synthetic flight data with chosen effects in the truth, written as a bag (`magsat flight`);
* :func:`diagnose` - the sim-to-real gap diagnosis of a bag (`magsat diagnose`), a report dict;
* :func:`campaign` - a seeded Monte Carlo campaign from a spec file (`magsat campaign`);
* :func:`paper` - the seed paper's numbers with verdicts, and optionally its figures (`magsat paper`).

Bad input raises :class:`MagsatError` (its subclasses name what is wrong and the valid range).
"""
from __future__ import annotations

import os
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .bag.load import load_bag
from .core.errors import MagsatError
from .core.params import Params, load_params
from .sim import SimResult, simulate

if TYPE_CHECKING:
    from .diagnosis.result import DiagnosisReport

__all__ = ["simulate", "load_params", "load_bag", "flight", "diagnose", "campaign", "paper", "Params",
           "SimResult", "MagsatError"]


def flight(out: str | os.PathLike[str], days: float, effects: str | None = None, seed: int = 1,
           epoch: str | None = None, model: str | None = None, commands: str | None = None,
           csv: bool = False) -> dict[str, Any]:
    """Generate flight data and write it to the bag ``out`` (a CSV file with ``csv`` or a ``.csv`` name).

    ``effects``: the truth's departures from the model, e.g. ``"superrotation=1"`` (docs/DIAGNOSIS.md lists
    the library); ``model``: the prelaunch model's config file (default config/magsat.yaml); ``commands``: extra
    ground commands as in `magsat flight --commands`. The labels of what was flown go to ``out``'s manifest
    file only. Returns the summary `magsat flight --json` prints (output, manifest, message counts, gaps).
    """
    from .diagnosis.api import run_flight

    return run_flight(effects, float(days), epoch, int(seed), os.fspath(out), model=model, csv=csv,
                      commands=commands)


def diagnose(bag: str | os.PathLike[str], model: str | None = None, train_days: float | None = None,
             holdout_days: float | None = None, figures: str | os.PathLike[str] | None = None,
             effects: str | None = None) -> "DiagnosisReport":
    """Diagnose the gap between the flight data in ``bag`` and the model: a
    :class:`magsat_ros.diagnosis.result.DiagnosisReport` (its ``verdict``, the fitted effects with uncertainties
    in ``fits``, the held-out residuals before and after in ``shrinkage``); ``.to_dict()`` is what
    `magsat diagnose --json` prints.

    ``figures``: a directory for the PNG figures; ``effects``: a comma-separated subset of the effect library.
    """
    from .diagnosis.api import run_diagnose

    rep, _text = run_diagnose(os.fspath(bag), model=model, train_days=train_days, holdout_days=holdout_days,
                              figures=None if figures is None else os.fspath(figures), effects=effects)
    return rep


def campaign(spec: str | os.PathLike[str] | Mapping[str, Any], scheduler: Any = None) -> Any:
    """Run a Monte Carlo campaign: ``spec`` is a spec YAML file (config/campaign_default.yaml) or its content
    as a mapping; ``scheduler`` None runs local batches, else a Dask scheduler address or Client. Returns the
    :class:`magsat_ros.campaign.CampaignRun` (its ``output`` holds every member's series)."""
    from .campaign import load_spec, run_campaign, spec_from_dict

    s = spec_from_dict(dict(spec)) if isinstance(spec, Mapping) else load_spec(os.fspath(spec))
    return run_campaign(s, scheduler=scheduler)


def paper(out: str | os.PathLike[str] | None = None, quick: bool = False,
          params_path: str | None = None) -> dict[str, Any]:
    """The seed paper's statements, one row each with the reproduced value and a verdict (agrees, differs,
    input); with ``out``, Figs. 4-6 and 8-11 are drawn there. The report `magsat paper --json` prints."""
    from .cli.cmd_paper import run_paper

    rep, _text = run_paper(None if out is None else os.fspath(out), quick=quick, params_path=params_path,
                           figures=out is not None, progress=lambda _msg: None)
    return rep
