"""Benchmarks behind `magsat bench`: core (headless), ros (lockstep graph), bag (recorder), diagnose."""
