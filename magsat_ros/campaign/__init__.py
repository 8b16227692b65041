"""Monte Carlo campaigns: seeded dispersions of batchable parameters, run in batches
through the headless simulator locally or on a Dask cluster, checked to really reach the simulation, stored
in one Parquet file, summarized in a table and figures. See docs/CAMPAIGN.md."""
from __future__ import annotations

from .errors import CampaignError, DispersionNotAppliedError, ResultsError, SpecError
from .results import CampaignResults, read_results, write_results
from .run import SERIES, BatchOutput, CampaignRun, rerun_member, run_batch, run_campaign
from .sampling import MemberDraw, draw_members, member_draw, member_seed_sequence
from .spec import CampaignSpec, Dispersion, load_spec, spec_from_dict
from .verify import verify_dispersions

__all__ = ["CampaignError", "DispersionNotAppliedError", "ResultsError", "SpecError", "CampaignResults",
           "read_results", "write_results", "SERIES", "BatchOutput", "CampaignRun", "rerun_member", "run_batch",
           "run_campaign", "MemberDraw", "draw_members", "member_draw", "member_seed_sequence", "CampaignSpec",
           "Dispersion", "load_spec", "spec_from_dict", "verify_dispersions"]
