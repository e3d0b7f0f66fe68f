"""DDS the way ROS 2 uses it: the domain, discovery, topic names, QoS, readers and writers.

* **Domain**: ``ROS_DOMAIN_ID`` (default 0; 0-232, the ids whose ports fit in 16 bits).
* **Discovery**: loopback only unless told otherwise. Without a ``CYCLONEDDS_URI`` of the
  user's, the participant gets a configuration (:func:`loopback_config`) with the loopback
  interface, multicast off and the one unicast peer 127.0.0.1: no packet leaves the
  machine. This is what ``ROS_LOCALHOST_ONLY=1`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE=
  LOCALHOST`` ask of rmw_cyclonedds, and it is also the default here (unset), so that a
  node started on a laptop cannot drive a chair on the lab's network by accident.
  ``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET`` (with ``ROS_LOCALHOST_ONLY`` not 1) gives Cyclone
  DDS's own defaults (multicast on the machine's interfaces), as ROS 2 does; a user's
  ``CYCLONEDDS_URI`` always wins.
* **Names**: a ROS 2 topic ``/ns/name`` is the DDS topic ``rt/ns/name``
  (:func:`dds_topic`); relative names resolve against the node's namespace, remaps as
  ``-r FROM:=TO`` do (:func:`resolve`). Types are rosidl's ``pkg::msg::dds_::Name_``
  (:mod:`mpcshare.ros2.msgs`), classic CDR (XCDR1) as rmw_cyclonedds writes them.
* **QoS** as ROS 2 nodes expect (:data:`QOS`): ``scan`` and ``odom`` read best effort (they
  match a driver's SensorDataQoS and a reliable writer alike), ``clock`` best effort, depth 1
  (rclcpp's ClockQoS); ``joy``, ``goal``, ``cmd_vel`` and the state reliable, keep-last 10
  (ROS 2's default profile); everything volatile.

Each reader runs a thread of its own that takes the raw samples and decodes them one by one
(:class:`Participant.read`): a sample that does not decode as its type is counted, not
crashed on, and the others still arrive.
"""

from __future__ import annotations

import os
import random
import socket
import threading
from collections.abc import Callable, Mapping
from typing import Any

from cyclonedds._clayer import ddspy_take, ddspy_write
from cyclonedds.core import InstanceState, ReadCondition, SampleState, ViewState, WaitSet
from cyclonedds.domain import Domain, DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.qos import Policy, Qos
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from mpcshare.errors import InputError

__all__ = ["MAX_DOMAIN", "QOS", "Participant", "discovery", "domain_id", "dds_topic",
           "free_domain", "loopback_config", "loopback_env", "resolve"]

#: The largest ROS_DOMAIN_ID whose DDS ports (7400 + 250 id + ...) fit in 16 bits.
MAX_DOMAIN = 232

#: Participants on one machine and domain that loopback discovery reaches (each gets an index).
MAX_PARTICIPANTS = 32

_XCDR1 = Policy.DataRepresentation(use_cdrv0_representation=True)
_RELIABLE = Qos(Policy.Reliability.Reliable(duration(milliseconds=100)),
                Policy.History.KeepLast(10), Policy.Durability.Volatile, _XCDR1)
_SENSOR = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(5),
              Policy.Durability.Volatile, _XCDR1)
_CLOCK = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1),
             Policy.Durability.Volatile, _XCDR1)

#: The QoS of each of the node's topics (its readers' and writers').
QOS: dict[str, Qos] = {
    "scan": _SENSOR, "odom": _SENSOR, "clock": _CLOCK, "joy": _RELIABLE,
    "cmd_vel_human": _RELIABLE, "goal": _RELIABLE, "cmd_vel": _RELIABLE, "state": _RELIABLE,
    "reliable": _RELIABLE,
}

_ANY = SampleState.Any | ViewState.Any | InstanceState.Any


def domain_id(env: Mapping[str, str] | None = None) -> int:
    """``ROS_DOMAIN_ID`` (default 0), checked: bad is an :class:`InputError`."""
    env = os.environ if env is None else env
    text = env.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    try:
        d = int(text)
    except ValueError:
        d = -1
    if not 0 <= d <= MAX_DOMAIN:
        raise InputError("ROS_DOMAIN_ID", "(environment)",
                         f"must be an integer in 0..{MAX_DOMAIN}, got {text!r}")
    return d


def loopback_config() -> str:
    """Cyclone DDS's configuration for loopback only: 127.0.0.1, no multicast, one peer."""
    return (
        '<CycloneDDS xmlns="https://cdds.io/config"><Domain Id="any">'
        '<General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces>'
        "<AllowMulticast>false</AllowMulticast></General>"
        "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
        f"<MaxAutoParticipantIndex>{MAX_PARTICIPANTS}</MaxAutoParticipantIndex>"
        '<Peers><Peer Address="127.0.0.1"/></Peers></Discovery>'
        "</Domain></CycloneDDS>")


def discovery(env: Mapping[str, str] | None = None) -> str | None:
    """The configuration to create the domain with (None: Cyclone reads its own).

    None when the user gave ``CYCLONEDDS_URI`` (Cyclone DDS reads it) or asked for the
    subnet (``ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET``, ``ROS_LOCALHOST_ONLY`` not 1);
    otherwise :func:`loopback_config`. A value ROS 2 does not know is an :class:`InputError`.
    """
    env = os.environ if env is None else env
    if env.get("CYCLONEDDS_URI", "").strip():
        return None
    local = env.get("ROS_LOCALHOST_ONLY", "").strip()
    if local not in ("", "0", "1"):
        raise InputError("ROS_LOCALHOST_ONLY", "(environment)", f"must be 0 or 1, got {local!r}")
    rng = env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "").strip().upper()
    if rng not in ("", "LOCALHOST", "SUBNET", "SYSTEM_DEFAULT"):
        raise InputError("ROS_AUTOMATIC_DISCOVERY_RANGE", "(environment)",
                         f"must be LOCALHOST, SUBNET or SYSTEM_DEFAULT, got {rng!r} (OFF: "
                         "no discovery, is not supported: set CYCLONEDDS_URI instead)")
    if local != "1" and rng in ("SUBNET", "SYSTEM_DEFAULT"):
        return None
    return loopback_config()


def free_domain(rng: random.Random | None = None, tries: int = 200) -> int:
    """A domain id in 1..MAX_DOMAIN whose discovery ports on 127.0.0.1 are free right now.

    For tests and benchmarks (each on a domain of its own): a domain in use by someone
    else's participants has its unicast ports bound. Racy by nature; ids near the top are
    avoided less than the popular low ones.
    """
    rng = rng or random.Random(os.getpid())
    for _ in range(tries):
        d = rng.randint(1, MAX_DOMAIN)
        base = 7400 + 250 * d
        ports = [base + 10 + 2 * i for i in range(4)] + [base + 11 + 2 * i for i in range(4)]
        ok = True
        for p in ports:
            with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
                try:
                    s.bind(("127.0.0.1", p))
                except OSError:
                    ok = False
                    break
        if ok:
            return d
    raise RuntimeError("no free DDS domain on 127.0.0.1")


def loopback_env(domain: int, base: Mapping[str, str] | None = None) -> dict[str, str]:
    """The environment of a process on ``domain``, loopback only (tests, benchmarks).

    ``ROS_DOMAIN_ID``, ``ROS_LOCALHOST_ONLY=1`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE=
    LOCALHOST``; a ``CYCLONEDDS_URI`` of the caller's is dropped, so that no test talks to
    anything but 127.0.0.1.
    """
    env = dict(os.environ if base is None else base)
    env.pop("CYCLONEDDS_URI", None)
    env.update(ROS_DOMAIN_ID=str(int(domain)), ROS_LOCALHOST_ONLY="1",
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST", PYTHONUNBUFFERED="1")
    return env


def resolve(name: str, namespace: str = "/", node: str = "shared_control",
            remaps: Mapping[str, str] | None = None) -> str:
    """A ROS 2 topic's fully qualified name: relative to ``namespace``, then remapped.

    ``~/x`` is the node's private ``NS/NODE/x``. A remap's FROM and TO are expanded the
    same way and FROM matches the expanded name, as in rcl.
    """
    def expand(n: str) -> str:
        ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
        if n.startswith("~"):
            n = f"{ns}/{node}/{n[1:].lstrip('/')}"
        elif not n.startswith("/"):
            n = f"{ns}/{n}"
        return "/" + "/".join(p for p in n.split("/") if p)

    full = expand(name)
    for src, dst in (remaps or {}).items():
        if expand(src) == full:
            return expand(dst)
    return full


def dds_topic(ros_name: str) -> str:
    """A ROS 2 topic's DDS name: ``/scan`` -> ``rt/scan``."""
    return "rt/" + ros_name.lstrip("/")


class Participant:
    """One DDS participant, with its writers and its readers' threads.

    Parameters
    ----------
    domain : int, optional
        The domain id (default: ``ROS_DOMAIN_ID``).
    env : mapping, optional
        The environment to read (default ``os.environ``).
    """

    def __init__(self, domain: int | None = None, env: Mapping[str, str] | None = None) -> None:
        self.domain_id = domain_id(env) if domain is None else int(domain)
        cfg = discovery(env)
        # The Domain object carries the configuration; it must outlive the participant.
        self._domain = Domain(self.domain_id, cfg) if cfg is not None else None
        self.dp = DomainParticipant(self.domain_id)
        self._topics: dict[str, Topic] = {}
        self._threads: list[threading.Thread] = []
        self.stopping = threading.Event()

    def topic(self, name: str, cls: type) -> Topic:
        """The DDS topic of the ROS 2 topic ``name`` (fully qualified) with type ``cls``."""
        dn = dds_topic(name)
        if dn not in self._topics:
            self._topics[dn] = Topic(self.dp, dn, cls)
        return self._topics[dn]

    def writer(self, name: str, cls: type, qos: Qos) -> DataWriter:
        """A writer on ROS 2 topic ``name``."""
        return DataWriter(self.dp, self.topic(name, cls), qos=qos)

    def read(self, name: str, cls: type, qos: Qos, handler: Callable[[Any], None],
             bad: Callable[[], None] | None = None, raw: bool = False) -> DataReader:
        """A reader on ``name`` whose thread calls ``handler(msg)`` for every sample.

        A sample that does not decode as ``cls`` calls ``bad()`` instead. ``raw``: the
        handler gets the sample's bytes as they came off the wire (the CDR encapsulation
        header first), undecoded.
        """
        reader = DataReader(self.dp, self.topic(name, cls), qos=qos)
        decode = bytes if raw else cls.deserialize  # type: ignore[attr-defined]
        th = threading.Thread(target=self._pump, args=(reader, decode, handler, bad),
                              name=f"dds {name}", daemon=True)
        self._threads.append(th)
        th.start()
        return reader

    def _pump(self, reader: DataReader, decode: Any, handler: Callable[[Any], None],
              bad: Callable[[], None] | None) -> None:
        ws = WaitSet(self.dp)
        ws.attach(ReadCondition(reader, _ANY))
        while not self.stopping.is_set():
            ws.wait(duration(milliseconds=100))
            got = ddspy_take(reader._ref, _ANY, 64)
            if isinstance(got, int):  # an error code: the reader is gone
                return
            for data, info in got:
                if not info.valid_data:
                    continue
                try:
                    msg = decode(data)
                except Exception:  # noqa: BLE001 (any malformed CDR)
                    if bad is not None:
                        bad()
                    continue
                if self.stopping.is_set():
                    return
                handler(msg)

    def write_raw(self, writer: DataWriter, data: bytes) -> None:
        """Put ``data`` (CDR, its header first) on ``writer``'s topic unchecked (tests)."""
        ret = ddspy_write(writer._ref, data)
        if ret < 0:
            raise RuntimeError(f"dds write failed: {ret}")

    def close(self) -> None:
        """Stop the readers' threads and delete the participant."""
        self.stopping.set()
        for th in self._threads:
            if th is not threading.current_thread():
                th.join(2.0)
        self._topics.clear()
        del self.dp
        self._domain = None
