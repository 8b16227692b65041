"""Robustness tooling: the soak run (memory flatness, message counts vs the step count)."""
