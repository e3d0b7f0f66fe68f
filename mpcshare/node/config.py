"""The node's parameters on any middleware: its own keys, and every scenario key.

One tree of parameters, whatever carried it: ROS 1's private parameters (``~name``, nested
namespaces), ROS 2's (``-p name:=value``, a ``--params-file``'s ``ros__parameters``). Nested
keys join with dots, so ROS 1's ``~safety/joystick_timeout`` (a launch file's ``<param
name="safety/joystick_timeout">`` or a ``<rosparam>`` block ``safety: {joystick_timeout:
0.3}``) and ROS 2's ``safety.joystick_timeout`` are the scenario key
``safety.joystick_timeout``, exactly as ``--set safety.joystick_timeout=0.3``. The node's own
keys are those of :data:`NODE_KEYS`; any other key is a scenario override, validated with the
scenario (an unknown key is one ``error:`` line, exit 2).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from mpcshare.errors import InputError
from mpcshare.node.params import NodeParams

__all__ = ["NODE_KEYS", "TOPICS", "NodeConfig", "config_from_params", "flatten"]

#: Topic names and their defaults (relative names: a namespace or a remap applies).
TOPICS = {
    "scan": "scan",
    "joy": "joy",
    "cmd_vel_human": "cmd_vel_human",
    "odom": "odom",
    "cmd_vel": "cmd_vel",
    "state": "shared_control/state",
    "goal": "goal",
}

#: The node's own private keys (besides ``topics.*``), with their defaults.
NODE_KEYS: dict[str, Any] = {
    "scenario": "paper-doorway",
    "mode": "collaborative",
    "scheme": None,  # None: the scenario's; or a name of mpcshare.node.SCHEMES
    "human_input": "joy",  # joy: sensor_msgs/Joy on topics.joy; twist: Twist on cmd_vel_human
    "tick": "scan",  # scan: tick on each scan (low latency); timer: every T
    "joy.linear_axis": 1,
    "joy.angular_axis": 0,
    "joy.linear_scale": 1.0,
    "joy.angular_scale": 1.0,
    "joy.deadzone": 0.0,
    "laser_offset.x": None,
    "laser_offset.y": 0.0,
    "laser_offset.yaw": 0.0,
    "odom_timeout": 0.5,
    "sync_wait": 0.0,  # [s] wall time: wait for odometry and stick of the scan's stamp
    "trace": "",
    **{f"topics.{k}": v for k, v in TOPICS.items()},
}


_FIELD_KEYS = {
    "joy_linear_axis": "joy.linear_axis", "joy_angular_axis": "joy.angular_axis",
    "joy_deadzone": "joy.deadzone", "odom_timeout": "odom_timeout",
}


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """A parameter tree as dotted keys (``{"a": {"b": 1}}`` -> ``{"a.b": 1}``)."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out.update(flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _toml(v: Any) -> str:
    """A parameter's value as the TOML text ``--set`` parses."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float) and v != v:
        return "nan"
    return json.dumps(v)


@dataclass(frozen=True)
class NodeConfig:
    """The node's configuration: scenario, overrides, inputs, topics."""

    scenario: str
    mode: str
    scheme: str | None
    overrides: tuple[str, ...]
    node: NodeParams
    topics: dict[str, str] = field(default_factory=dict)
    human_input: str = "joy"
    tick: str = "scan"
    trace: str = ""
    sync_wait: float = 0.0


def config_from_params(private: Mapping[str, Any], scenario: str | None = None,
                       mode: str | None = None, overrides: tuple[str, ...] = (),
                       scheme: str | None = None, source: str = "~param") -> NodeConfig:
    """Split the parameters into the node's keys and the scenario's overrides.

    ``scenario``, ``mode`` and ``overrides`` from the command line win over the parameters
    (overrides are applied after the parameters' own). ``source`` names where the
    parameters came from in an error line (ROS 1: ``~param``).
    """
    flat = flatten(private)
    vals = {k: flat.pop(k, d) for k, d in NODE_KEYS.items()}
    for key in ("mode", "human_input", "tick"):
        vals[key] = str(vals[key])
    if vals["scheme"] is not None:
        vals["scheme"] = str(vals["scheme"])
    if scheme is not None:
        vals["scheme"] = scheme
    choices = {"mode": ("collaborative", "human", "anm"), "human_input": ("joy", "twist"),
               "tick": ("scan", "timer")}
    if mode is not None:
        vals["mode"] = mode
    for key, allowed in choices.items():
        if vals[key] not in allowed:
            raise InputError(source, key, f"must be one of {', '.join(allowed)}, "
                             f"got {vals[key]!r}")
    try:
        node = NodeParams(
            joy_linear_axis=int(vals["joy.linear_axis"]),
            joy_angular_axis=int(vals["joy.angular_axis"]),
            joy_linear_scale=float(vals["joy.linear_scale"]),
            joy_angular_scale=float(vals["joy.angular_scale"]),
            joy_deadzone=float(vals["joy.deadzone"]),
            laser_x=None if vals["laser_offset.x"] is None else float(vals["laser_offset.x"]),
            laser_y=float(vals["laser_offset.y"]),
            laser_yaw=float(vals["laser_offset.yaw"]),
            odom_timeout=float(vals["odom_timeout"]),
        )
    except (TypeError, ValueError) as e:
        text = str(e)
        key, _, msg = text.partition(": ")
        key = _FIELD_KEYS.get(key, key)
        raise InputError(source, key if msg else "(node)", msg or text) from None
    try:
        sync_wait = float(vals["sync_wait"])
    except (TypeError, ValueError):
        sync_wait = math.nan
    if not (sync_wait >= 0.0 and math.isfinite(sync_wait)):
        raise InputError(source, "sync_wait", f"must be >= 0 s, got {vals['sync_wait']!r}")
    own = tuple(f"{k}={_toml(v)}" for k, v in sorted(flat.items()))
    return NodeConfig(
        scenario=str(scenario if scenario is not None else vals["scenario"]),
        mode=vals["mode"], scheme=vals["scheme"], overrides=own + tuple(overrides), node=node,
        topics={k: str(vals[f"topics.{k}"]) for k in TOPICS},
        human_input=vals["human_input"], tick=vals["tick"], trace=str(vals["trace"]),
        sync_wait=sync_wait,
    )
