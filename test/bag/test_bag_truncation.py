"""A bag cut at random points (a writer killed mid-chunk) still opens, losing at most the chunk being
written; `repair` rewrites it whole. Truth: the complete file's own chunk index (the mcap library's seeking
reader) says which messages lie in chunks that end before each cut."""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rclpy.serialization import serialize_message
from std_msgs.msg import Float64

from magsat_ros.bag.load import load_bag
from magsat_ros.bag.reader import BagReader
from magsat_ros.bag.repair import repair_bag
from magsat_ros.bag.writer import BagWriter

N = 3000
CUTS = 25          # random cut points, seeded


@pytest.fixture(scope="module")
def full_bag(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("tr") / "full"
    with BagWriter(path, chunk_size_bytes=2048) as w:
        t = w.add_topic("/x", "std_msgs/msg/Float64")
        for k in range(N):
            w.write(t, k * 1000, serialize_message(Float64(data=float(k))), k, k + 1)
    return path


def _chunk_ends(mcap: Path) -> list[tuple[int, int, int]]:
    """(start offset, end offset, messages) of every chunk record, from the summary's chunk index."""
    with open(mcap, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        out = []
        for ci in summary.chunk_indexes:
            n = sum(1 for _ in _messages_in(reader, ci))
            out.append((ci.chunk_start_offset, ci.chunk_start_offset + ci.chunk_length, n))
    return out


def _messages_in(reader, ci):
    for _s, _c, m in reader.iter_messages(starting_at=ci.message_start_time, ending_at=ci.message_end_time,
                                          log_time_order=False):
        yield m


def test_truncated_bag_opens_with_every_complete_chunk(full_bag: Path, tmp_path: Path) -> None:
    mcap = next(full_bag.glob("*.mcap"))
    size = mcap.stat().st_size
    ends = _chunk_ends(mcap)
    assert len(ends) > 20, "the test needs many chunks"
    per_chunk_max = max(n for _s, _e, n in ends)
    rng = np.random.default_rng(4)
    data = mcap.read_bytes()
    for cut in sorted(rng.integers(100, size - 1, CUTS)):
        bag = tmp_path / f"cut{cut}"
        bag.mkdir()
        shutil.copy(full_bag / "metadata.yaml", bag / "metadata.yaml")
        (bag / mcap.name).write_bytes(data[:cut])
        r = BagReader(bag)
        expected = sum(n for _start, end, n in ends if end <= cut)
        assert r.truncated
        assert r.message_count == expected, f"cut at {cut}"
        # loss bound: of the chunks the writer had begun to write before the cut, at most one is lost
        begun = sum(n for start, _end, n in ends if start < cut)
        assert begun - r.message_count <= per_chunk_max
        # the readable part is exactly a prefix of the recording, in order
        vals = load_bag(r)["/x"]["data"]
        np.testing.assert_array_equal(vals, np.arange(expected, dtype=float))


def test_cut_inside_the_last_chunk_loses_only_that_chunk(full_bag: Path, tmp_path: Path) -> None:
    mcap = next(full_bag.glob("*.mcap"))
    ends = _chunk_ends(mcap)
    (_s1, last_end, last_n), (_s0, prev_end, _n0) = ends[-1], ends[-2]
    bag = tmp_path / "lastchunk"
    bag.mkdir()
    (bag / mcap.name).write_bytes(mcap.read_bytes()[: (prev_end + last_end) // 2])
    assert BagReader(bag).message_count == N - last_n


def test_repair_rewrites_a_truncated_bag_whole(full_bag: Path, tmp_path: Path) -> None:
    from rosbags.highlevel import AnyReader

    mcap = next(full_bag.glob("*.mcap"))
    bag = tmp_path / "damaged"
    bag.mkdir()
    shutil.copy(full_bag / "metadata.yaml", bag / "metadata.yaml")
    (bag / mcap.name).write_bytes(mcap.read_bytes()[: mcap.stat().st_size // 2])
    before = BagReader(bag).message_count
    report = repair_bag(bag)
    assert report["was_truncated"] and report["messages"] == before
    r = BagReader(bag)
    assert not r.truncated and r.message_count == before
    with AnyReader([bag]) as ar:   # a strict reader: needs the summary and metadata.yaml counts
        assert sum(c.msgcount for c in ar.connections) == before
        assert sum(1 for _ in ar.messages()) == before
    assert (bag / (mcap.name + ".damaged")).is_file()
