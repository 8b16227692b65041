"""Errors of the campaign layer; the CLI prints each as one line (exit 2)."""
from __future__ import annotations

from ..core.errors import MagsatError

__all__ = ["CampaignError", "SpecError", "DispersionNotAppliedError", "ResultsError"]


class CampaignError(MagsatError):
    """Base class of campaign errors."""


class SpecError(CampaignError, ValueError):
    """A campaign spec key is unknown, missing, of the wrong type or out of range."""


class DispersionNotAppliedError(CampaignError):
    """A dispersed key would not reach the simulation (the simulator ignores it per member)."""


class ResultsError(CampaignError):
    """A results file is missing, foreign or does not hold the requested member."""
