"""The interface control document's table is the one the code carries, and every listed type is importable."""
from pathlib import Path

from magsat_ros.ros.runtime.interface import TOPIC_TABLE, message_type, render_markdown

import pytest

ROOT = Path(__file__).resolve().parents[3]
DOC = ROOT / "docs" / "ROS_INTERFACE.md"


@pytest.mark.parametrize("doc", [DOC, ROOT / "README.md"], ids=["ROS_INTERFACE.md", "README.md"])
def test_docs_table_matches_the_code_table(doc):
    text = doc.read_text(encoding="utf-8")
    table = text.split("<!-- TABLE BEGIN -->\n", 1)[1].split("<!-- TABLE END -->", 1)[0]
    assert table == render_markdown()


def test_every_documented_type_is_a_standard_message_or_service():
    allowed = {"std_msgs", "geometry_msgs", "sensor_msgs", "nav_msgs", "diagnostic_msgs", "std_srvs", "rosgraph_msgs"}
    for row in TOPIC_TABLE:
        if row["kind"] in ("topic", "service"):
            assert row["type"].split("/")[0] in allowed, row
            assert message_type(row["type"]) is not None
