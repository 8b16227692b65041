"""Reproduction of the seed paper's analyses: the seed-number table, the mission-life scenarios and figures.

ROS-free. ``seed_table`` builds the table of `magsat paper`; ``scenarios`` holds the orbit conditions each
analysis uses (mission replay dates, circular-orbit roll-yaw runs); ``figures`` draws the PNGs.
"""
