"""Tools that run nodes against recorded data (FSW substitution)."""
