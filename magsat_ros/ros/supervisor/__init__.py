"""The launch supervisor (spawn, watch, restart policy, progress, summary) and the soak run."""
