"""Bags: rosbag2-compatible MCAP recording, reading, repair, digest, export and ``load_bag``.

ROS-free except ``bench`` (which starts ROS processes): the reader, ``load_bag``, info, digest, export and
repair need only ``mcap``, ``rosbags``, ``numpy`` and ``PyYAML``. The recorder and replay nodes live in
``magsat_ros.ros.nodes.recorder`` / ``magsat_ros.ros.nodes.replay``. See docs/BAGS.md.
"""
from __future__ import annotations

from .digest import bag_digest
from .errors import BagCorruptError, BagError, BagExistsError, BagTypeError, NotABagError, UnknownTopicError
from .info import bag_info
from .load import load_bag
from .reader import BagMessage, BagReader, TopicMeta, open_bag
from .repair import repair_bag
from .writer import BagWriter

__all__ = ["load_bag", "BagReader", "BagWriter", "BagMessage", "TopicMeta", "open_bag", "bag_info", "bag_digest",
           "repair_bag", "BagError", "BagExistsError", "NotABagError", "BagCorruptError", "UnknownTopicError",
           "BagTypeError"]
