"""A node's parameters: the schema keys it declares (with their unit, range and source), the model of the
parameter files it was started with, the ``-p`` values typed on its command line, and the set-parameters
callback that refuses a value outside its key's range."""
from __future__ import annotations

from pathlib import Path
from typing import Any, Sequence

from rclpy.node import Node
from rclpy.parameter import Parameter

from ...core import schema
from ...core.errors import ParameterError
from ...core.params import Params, load_params, read_param_file

__all__ = ["params_files", "param_args", "model_from_files", "ros_value", "params_from_node", "refuse_out_of_range",
           "descriptor"]


def params_files(argv: Sequence[str]) -> list[str]:
    """The ``--params-file`` paths among the ROS arguments of ``argv``, in order."""
    out: list[str] = []
    in_ros = False
    for i, a in enumerate(argv):
        if a == "--ros-args":
            in_ros = True
        elif a == "--":
            in_ros = False
        elif in_ros and a == "--params-file" and i + 1 < len(argv):
            out.append(argv[i + 1])
    return out


def param_args(argv: Sequence[str], node: str) -> dict[str, Any]:
    """The ``-p key:=value`` (or ``-p node:key:=value`` for ``node``) among the ROS arguments, values read as YAML
    as ROS reads them. ROS ranks a ``/<node>`` section of a parameter file above a plain ``-p``; the node applies
    these last, so a value typed on the command line is the one the node flies."""
    import yaml

    out: dict[str, Any] = {}
    in_ros = False
    for i, a in enumerate(argv):
        if a == "--ros-args":
            in_ros = True
        elif a == "--":
            in_ros = False
        elif in_ros and a in ("-p", "--param") and i + 1 < len(argv) and ":=" in argv[i + 1]:
            name, text = argv[i + 1].split(":=", 1)
            target, _, key = name.rpartition(":")
            if target in ("", node):
                try:
                    out[key] = yaml.safe_load(text)
                except yaml.YAMLError:
                    out[key] = text
    return out


def model_from_files(paths: Sequence[str]) -> dict[str, Any]:
    """The schema keys set by the parameter files ``paths`` (all sections, later files win). Other keys are the
    nodes' run-time parameters (``lockstep``, ``faults_file``, ...), left to ROS; ``magsat launch`` checks its
    --config file with ``load_params`` before it starts any process."""
    known = schema.load_schema()
    out: dict[str, Any] = {}
    for path in paths:
        out.update({k: v for k, v in read_param_file(Path(path)).items() if k in known})
    return out


def ros_value(value: Any) -> Any:
    if isinstance(value, (list, tuple)) or type(value).__name__ == "array":
        return [float(v) for v in value]
    return value


def params_from_node(node: Node, files: dict[str, Any] | None = None) -> Params:
    """The core Params: the model of the node's parameter files, with the node's declared keys as they are now
    (a ``-p key:=value`` included); validated."""
    overrides = dict(files or {})
    for key in schema.node_keys(node.get_name()):
        if node.has_parameter(key):
            overrides[key] = ros_value(node.get_parameter(key).value)
    return load_params(overrides=overrides)


def refuse_out_of_range(params: Sequence[Parameter]) -> Any:
    """Set-parameters callback: refuse the whole call if any schema key in it is out of its range or of the
    wrong type; the reason is the one line naming key, value, unit and range."""
    from rcl_interfaces.msg import SetParametersResult

    known = schema.load_schema()
    for p in params:
        if p.name in known:
            try:
                known[p.name].check(ros_value(p.value))
            except ParameterError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)


def descriptor(spec: schema.Spec) -> Any:
    from rcl_interfaces.msg import ParameterDescriptor

    text = f"{spec.unit}; valid {spec.range_text()}; source: {spec.source}" + (f" ({spec.note})" if spec.note else "")
    return ParameterDescriptor(name=spec.key, description=text, dynamic_typing=True)
