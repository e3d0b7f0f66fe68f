"""ROS 2's command-line habits: ``--ros-args -p NAME:=VALUE --params-file FILE -r FROM:=TO``.

As rcl reads them: everything between ``--ros-args`` and ``--`` (or the end) is ROS's;
``-p``/``--param NAME:=VALUE`` sets a parameter (VALUE read as YAML, as ``ros2 run`` does),
``--params-file FILE`` loads a YAML file in ROS 2's format::

    shared_control:            # the node's name; also /shared_control, /NS/shared_control,
      ros__parameters:         # /** and /**/shared_control
        scenario: paper-doorway
        safety:                # nested keys, or dotted names: safety.joystick_timeout
          joystick_timeout: 0.3

and ``-r``/``--remap FROM:=TO`` remaps a topic, ``__node:=NAME`` (``__name``) renames the
node and ``__ns:=/NS`` pushes it into a namespace. Parameters and files apply in the order
given (a later one wins). ``--log-level`` and ``--enclave`` are accepted and have no effect
(no rcl here). Anything else is one ``error:`` line, exit 2.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from mpcshare.errors import InputError
from mpcshare.node.config import flatten

__all__ = ["RosArgs", "parse_ros_args", "split_ros_args"]

_SRC = "--ros-args"


@dataclass
class RosArgs:
    """The ROS arguments of one command line."""

    params: dict[str, Any] = field(default_factory=dict)
    remaps: dict[str, str] = field(default_factory=dict)
    node_name: str = "shared_control"
    namespace: str = "/"


def split_ros_args(argv: Sequence[str]) -> tuple[list[str], list[str]]:
    """(the command's own arguments, ROS's arguments) of a command line."""
    own: list[str] = []
    ros: list[str] = []
    inside = False
    for a in argv:
        if a == "--ros-args":
            inside = True
        elif inside and a == "--":
            inside = False
        elif inside:
            ros.append(a)
        else:
            own.append(a)
    return own, ros


def _pair(text: str, flag: str) -> tuple[str, str]:
    name, sep, value = text.partition(":=")
    if not sep or not name:
        raise InputError(_SRC, flag, f"expected NAME:=VALUE, got {text!r}")
    return name, value


def _yaml_value(text: str, name: str) -> Any:
    try:
        return yaml.safe_load(text) if text.strip() else ""
    except yaml.YAMLError:
        raise InputError(_SRC, name, f"not a YAML value: {text!r}") from None


def _matches(key: str, node: str, namespace: str) -> bool:
    """Whether a params file's top-level key names this node (rcl's rules, simplified)."""
    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    full = f"{ns}/{node}"
    k = key if key.startswith("/") else "/" + key
    return k in (full, "/**", "/*", f"/**/{node}", f"/{node}") or (
        k.endswith("/*") and k[:-2] == ns)


def load_params_file(path: str, node: str, namespace: str) -> dict[str, Any]:
    """The node's ``ros__parameters`` from a ROS 2 parameter file, as dotted keys."""
    try:
        tree = yaml.safe_load(Path(path).read_text())
    except OSError as e:
        raise InputError(path, "(file)", e.strerror or str(e)) from None
    except yaml.YAMLError as e:
        raise InputError(path, "(yaml)", str(e).splitlines()[0]) from None
    if not isinstance(tree, dict):
        raise InputError(path, "(top level)", "must map node names to ros__parameters")
    out: dict[str, Any] = {}
    for key, body in tree.items():
        if not _matches(str(key), node, namespace):
            continue
        if not isinstance(body, dict) or not isinstance(body.get("ros__parameters"), dict):
            raise InputError(path, str(key), "must hold a ros__parameters mapping")
        out.update(flatten(body["ros__parameters"]))
    return out


def parse_ros_args(args: Sequence[str]) -> RosArgs:
    """Read ROS's arguments (those :func:`split_ros_args` found); see the module docstring."""
    ra = RosArgs()
    remaps: list[tuple[str, str]] = []
    sources: list[tuple[str, str]] = []  # ("param", "a:=b") or ("file", path), in order
    it = iter(args)
    for a in it:
        if a in ("-p", "--param", "-r", "--remap", "--params-file", "--log-level",
                 "-e", "--enclave"):
            value = next(it, None)
            if value is None:
                raise InputError(_SRC, a, "needs a value")
            if a in ("-p", "--param"):
                sources.append(("param", value))
            elif a == "--params-file":
                sources.append(("file", value))
            elif a in ("-r", "--remap"):
                remaps.append(_pair(value, a))
        else:
            raise InputError(_SRC, a, "unknown ROS argument (known: -p, --params-file, -r, "
                             "--log-level, --enclave)")
    # A rule NODE:FROM:=TO is for the node called NODE only; names before topics.
    for src, dst in sorted(remaps, key=lambda r: not r[0].endswith(("__node", "__name"))):
        prefix, colon, base = src.rpartition(":")
        if colon and prefix != ra.node_name:
            continue
        if base in ("__node", "__name"):
            ra.node_name = dst
        elif base == "__ns":
            if not dst.startswith("/"):
                raise InputError(_SRC, "__ns", f"must be an absolute namespace, got {dst!r}")
            ra.namespace = dst
        else:
            ra.remaps[base] = dst
    for kind, value in sources:
        if kind == "file":
            ra.params.update(load_params_file(value, ra.node_name, ra.namespace))
        else:
            name, text = _pair(value, "-p")
            ra.params[name] = _yaml_value(text, name)
    return ra
