"""The hostile harness at the node: LaserScan, Joy, Twist and Odometry messages with bad fields.

Each case hands one hostile message to a :class:`~mpcshare.node.SharedControlNode` (called
directly, in this process: a case costs a tick, about a millisecond) that is otherwise
set up so that the message is the only thing that could make it move: the other inputs are
fresh and valid, and the input the message carries is missing (no scan, no odometry) or
neutral (a centred stick). The contract of a case (:func:`_check`):

* nothing raises, in the ``on_*`` call or in the tick;
* the message is a counted rejection: :attr:`SharedControlNode.rejected` grows by at least
  one (when the call returns, or at the tick that drops a sample stamped far in the
  future); the only messages accepted are the well-formed ones (:func:`_well_formed_scan`);
* the command is exactly zero, and it is the command of the same node without the
  message (a rejected message changes nothing the node sends);
* an accepted scan (negative increments, REP 117's NaN / +inf, ranges beyond range_max)
  gives a finite command within the platform's limits, and a scan with a negative
  increment gives the command of the same scan read forwards.

Before the fixes it found (each a break that makes it fail again): ``round(inf)`` raising
out of ``on_scan`` for an increment of 5e-324 or an angle of 1.8e308; a negative
``range_min`` accepted; ``tick(nan)`` driving at 0.5 m/s; a stick sample older than the one
held replacing it (a late deflection undoing a newer centring); faulty stick samples and
twists not counted.

Hypothesis draws the cases with a fixed seed (``derandomize=True``): the same cases every
run. :func:`test_node_harness_ran_enough_cases` checks that at least :data:`MIN_CASES` ran.
Recovery after a clock fault (a stamp far in the future must not lock out the next valid
messages) is checked by the named tests at the end.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mpcshare.node import SharedControlNode
from mpcshare.scenario import load_scenario
from mpcshare.world.scan import LaserScan

MIN_CASES = 1550
CASES: dict[str, int] = {}

FUZZ = settings(deadline=None, database=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.function_scoped_fixture])

#: The tick time of a case [s], and when the valid inputs were stamped (fresh at NOW).
NOW = 2.0
FRESH = NOW - 0.05
#: A stamp far in the future [s] (a clock that jumped a day, an epoch stamp on a sim clock).
FAR = NOW + 86400.0

SC = load_scenario("paper-obstacles")
PLATFORM = SC.platform

#: Hostile floats: NaN, infinities, the extremes, zero and signed zero, huge and tiny.
BAD = [math.nan, math.inf, -math.inf, 1e300, -1e300, 1.7976931348623157e308, 5e-324, -5e-324,
       0.0, -0.0, 1e6, -1e6, 1e12, -1.0, 2.0, 1e-12]
BAD_VALUES = st.sampled_from(BAD)
#: Stamps: not finite, before the clock's start, far ahead, and going backwards.
BAD_STAMPS = st.sampled_from([math.nan, math.inf, -math.inf, FAR, 1e18, 1e300, -1e9, -1.0,
                              NOW + 5.0])


@pytest.fixture(scope="module")
def node() -> SharedControlNode:
    """One node of paper-obstacles' paper scheme, reset for each case."""
    return SharedControlNode(SC)


def _clear_scan(t: float, n: int = 181) -> LaserScan:
    """A scan of the simulated LMS200's layout with every return 5 m away."""
    lp = SC.laser
    inc = (lp.angle_max - lp.angle_min) / (n - 1)
    return LaserScan(lp.angle_min, lp.angle_max, inc, lp.range_min, lp.range_max,
                     np.full(n, 5.0), time=t)


def _prime(node: SharedControlNode, *, odom: bool = True, joy: float = 1.0,
           scan: bool = True) -> None:
    """Reset and feed the valid inputs of a case; the stick ends at ``joy`` forward.

    Every input is given at t = 1 s and a first tick there releases the supervisor's
    switch-on latch (the stick centred), so that a deflected stick afterwards would drive.
    Then each input is refreshed at :data:`FRESH`, except the one a case brings
    (``odom=False``, ``scan=False``): the node holds only the sample of t = 1 s, stale at
    :data:`NOW`, so that without a valid message it stops.
    """
    node.reset(t0=0.0)
    node.on_odom((0.0, 0.0, 0.0), (0.0, 0.0), 1.0)
    node.on_joy([0.0, 0.0], 1.0)
    node.on_scan(_clear_scan(1.0))
    node.tick(1.0)
    assert node.status.fault == "", node.status
    if odom:
        node.on_odom((0.0, 0.0, 0.0), (0.0, 0.0), FRESH)
    node.on_joy([0.0, joy], FRESH)
    if scan:
        node.on_scan(_clear_scan(FRESH))


def _reference(node: SharedControlNode, **prime: object) -> tuple[float, float]:
    _prime(node, **prime)
    return node.tick(NOW)


def _check(family: str, node: SharedControlNode, send, prime: dict, *,
           accepted_ok: bool = False) -> tuple[bool, tuple[float, float]]:
    """One case: the reference tick, then the same with ``send(node)`` before it."""
    ref = _reference(node, **prime)
    assert ref == (0.0, 0.0), (family, "the case's node would move without the message", ref)
    _prime(node, **prime)
    before = sum(node.rejected.values())
    ok = send(node)
    cmd = node.tick(NOW)
    after = sum(node.rejected.values())
    assert all(math.isfinite(c) for c in cmd), (family, cmd)
    assert abs(cmd[0]) <= PLATFORM.v_max + 1e-9 and abs(cmd[1]) <= PLATFORM.omega_max + 1e-9
    assert node.status is not None and node.status.rejected == after
    if ok and accepted_ok and after == before:
        CASES[family] = CASES.get(family, 0) + 1
        return True, cmd
    assert after > before, (family, "not counted as a rejection", dict(node.rejected))
    assert cmd == (0.0, 0.0), (family, "a rejected message moved the platform", cmd,
                               node.status)
    CASES[family] = CASES.get(family, 0) + 1
    return False, cmd


# -- LaserScan -------------------------------------------------------------------------------

SCAN_FIELDS = ("angle_min", "angle_max", "angle_increment", "range_min", "range_max", "time")


def _well_formed_scan(f: dict) -> bool:
    """The scans a node may accept: finite fields, a consistent beam layout, at most one turn."""
    vals = [f[k] for k in SCAN_FIELDS]
    try:
        vals = [float(v) for v in vals]
        n = np.asarray(f["ranges"], dtype=float).size
    except (TypeError, ValueError):
        return False
    amin, amax, inc, rmin, rmax, t = vals
    if not all(math.isfinite(v) for v in vals) or inc == 0.0:
        return False
    if not 0.0 <= rmin < rmax or abs(amax - amin) > 2.0 * math.pi + 1e-6:
        return False
    if not math.isfinite((amax - amin) / inc) or n != round((amax - amin) / inc) + 1:
        return False
    return 1.0 <= t <= NOW + 1.0


@st.composite
def hostile_scans(draw) -> dict:
    """The clear scan's fields, one to three of them replaced by hostile values."""
    s = _clear_scan(FRESH)
    f = {k: getattr(s, k) for k in SCAN_FIELDS}
    f["ranges"] = s.ranges.copy()
    order = [*SCAN_FIELDS, "ranges", "length", "beams", "reverse", "type"]
    whats = draw(st.lists(st.sampled_from([*order, "ranges"]), min_size=1, max_size=3))
    for what in sorted(whats, key=order.index):  # a field of the wrong type last
        if what == "time":
            f["time"] = draw(BAD_STAMPS | st.sampled_from([FRESH - 5.0, 0.5]))
        elif what in SCAN_FIELDS:
            f[what] = draw(BAD_VALUES)
        elif what == "ranges":  # REP 117's codes and worse, in some or all beams
            r = np.asarray(f["ranges"], dtype=float).copy()
            if r.size:
                v = draw(BAD_VALUES)
                if draw(st.booleans()):
                    r[:] = v
                else:
                    r[draw(st.integers(0, r.size - 1))] = v
            f["ranges"] = r
        elif what == "length":  # ranges that do not match the angles
            n = draw(st.sampled_from([0, 1, 2, 180, 182, 361, 10**6]))
            f["ranges"] = np.full(n, 5.0)
        elif what == "beams":  # a layout of many beams, ranges to match
            n = draw(st.sampled_from([10**5 + 1, 10**6]))
            f["angle_increment"] = (f["angle_max"] - f["angle_min"]) / (n - 1)
            f["ranges"] = np.full(n, 5.0)
        elif what == "reverse":  # a laser mounted upside down: negative increment
            f["angle_min"], f["angle_max"] = f["angle_max"], f["angle_min"]
            f["angle_increment"] = -f["angle_increment"]
            f["ranges"] = np.asarray(f["ranges"])[::-1].copy()
        else:
            key = draw(st.sampled_from([*SCAN_FIELDS, "ranges"]))
            f[key] = draw(st.sampled_from([None, "x", "", [1.0, 2.0], b"\x00", object()]))
    return f


def _scan_of(f: dict) -> LaserScan:
    return LaserScan(f["angle_min"], f["angle_max"], f["angle_increment"], f["range_min"],
                     f["range_max"], f["ranges"], time=f["time"])


@settings(FUZZ, max_examples=500)
@given(f=hostile_scans())
def test_hostile_scans(node, f):
    accepted, cmd = _check("scan", node, lambda n: n.on_scan(_scan_of(f)),
                           {"scan": False}, accepted_ok=True)
    if not accepted:
        return
    assert _well_formed_scan(f), ("a malformed scan was accepted", f)
    if float(f["angle_increment"]) < 0:  # the same scan, read forwards: the same command
        g = dict(f, angle_min=f["angle_max"], angle_max=f["angle_min"],
                 angle_increment=-f["angle_increment"],
                 ranges=np.asarray(f["ranges"], dtype=float)[::-1].copy())
        _prime(node, scan=False)
        node.on_scan(_scan_of(g))
        assert node.tick(NOW) == cmd


# -- Joy and the human's twist -----------------------------------------------------------------

@st.composite
def hostile_joys(draw) -> tuple[list, float]:
    """A full-forward, full-left stick with a hostile axis, length, type or stamp."""
    axes: object = [1.0, 1.0, 0.0]
    stamp: object = FRESH
    whats = draw(st.lists(st.sampled_from(["axis", "axis", "stamp", "stamp", "backwards",
                                           "length", "type"]), min_size=1, max_size=2))
    for what in sorted(whats, key=["axis", "stamp", "backwards", "length", "type"].index):
        if what == "axis":
            axes[draw(st.integers(0, 1))] = draw(BAD_VALUES.filter(lambda v: not -1 <= v <= 1))
        elif what == "stamp":
            stamp = draw(BAD_STAMPS)
        elif what == "backwards":  # older than the centred sample the node holds
            stamp = draw(st.sampled_from([FRESH - 1e-6, FRESH - 0.05, 1.0, 0.0]))
        elif what == "length":
            axes = axes[:draw(st.integers(0, 1))]
        else:
            axes = draw(st.sampled_from([None, "ab", 1.0, [None, None], [b"x", "y"]]))
    return axes, stamp


@settings(FUZZ, max_examples=400)
@given(joy=hostile_joys())
def test_hostile_joys(node, joy):
    axes, stamp = joy
    _check("joy", node, lambda n: n.on_joy(axes, stamp), {"joy": 0.0})


@settings(FUZZ, max_examples=200)
@given(v=BAD_VALUES, w=BAD_VALUES, stamp=BAD_STAMPS | st.just(FRESH), which=st.integers(0, 2))
def test_hostile_twists(node, v, w, stamp, which):
    """A human's twist (``on_cmd``) beyond the platform's limits, not finite, or mis-stamped."""
    good = (PLATFORM.v_max, PLATFORM.omega_max)
    args = [v if which != 1 else good[0], w if which != 0 else good[1], stamp]
    if all(abs(a) <= 1.0 and math.isfinite(a) for a in (args[0] / good[0], args[1] / good[1])) \
            and stamp == FRESH:
        args[2] = FAR  # every case hostile somewhere
    _check("twist", node, lambda n: n.on_cmd(*args), {"joy": 0.0})


# -- Odometry ---------------------------------------------------------------------------------

QUATERNIONS = st.sampled_from([(0.0, 0.0, 0.0, 0.0), (math.nan, 0.0, 0.0, 1.0),
                               (0.0, 0.0, math.inf, 1.0), (0.0, 0.0, 1e-200, 1e-200),
                               (0.0, 0.0, 0.0, -0.0), (1e300, 1e300, 1e300, 1e300)])


@st.composite
def hostile_odometry(draw) -> tuple:
    """An odometry message (position, quaternion, twist, stamp) with hostile fields."""
    pos = [0.0, 0.0, 0.0]
    q = (0.0, 0.0, 0.0, 1.0)
    tw = [0.0, 0.0]
    stamp: float = FRESH
    for _ in range(draw(st.integers(1, 3))):
        what = draw(st.sampled_from(["position", "quaternion", "twist", "stamp"]))
        if what == "position":
            pos[draw(st.integers(0, 1))] = draw(BAD_VALUES.filter(lambda v: abs(v) > 1e5
                                                                 or math.isnan(v)))
        elif what == "quaternion":
            q = draw(QUATERNIONS)
        elif what == "twist":
            tw[draw(st.integers(0, 1))] = draw(BAD_VALUES.filter(lambda v: abs(v) > 100
                                                                or math.isnan(v)))
        else:
            stamp = draw(BAD_STAMPS.filter(lambda s: not -1e9 < s < NOW + 1.0))
    return pos, q, tw, stamp


@settings(FUZZ, max_examples=400)
@given(od=hostile_odometry())
def test_hostile_odometry(node, od):
    pos, q, tw, stamp = od
    _check("odometry", node, lambda n: n.on_odometry(pos, q, tw, stamp), {"odom": False})


@settings(FUZZ, max_examples=60)
@given(back=st.sampled_from([0.0, 0.5, 0.9, 1.0 - 1e-9, -0.0]), q=QUATERNIONS | st.just(
    (0.0, 0.0, 0.0, 1.0)))
def test_odometry_going_backwards(node, back, q):
    """Odometry older than the (stale) sample the node holds: rejected; the node stays stopped."""
    _check("odometry", node, lambda n: n.on_odometry((0.5, 0.0, 0.0), q, (0.2, 0.0), back),
           {"odom": False})


# -- the tick's own clock and the goal ------------------------------------------------------------

@settings(FUZZ, max_examples=60)
@given(now=st.sampled_from([math.nan, math.inf, -math.inf, 0.5, 1.0 - 1e-9, -1e300, 1e300]))
def test_hostile_tick_times(node, now):
    """A tick at a time that is not finite, or before the previous tick: zero, counted; one
    far ahead of every message: zero, the odometry stale."""
    _prime(node, joy=1.0)
    before = sum(node.rejected.values())
    cmd = node.tick(now)
    assert cmd == (0.0, 0.0), (now, cmd, node.status)
    if math.isfinite(now) and now > NOW:
        assert node.status.fault == "odom_stale"
    else:
        assert sum(node.rejected.values()) > before
    CASES["tick"] = CASES.get("tick", 0) + 1


@settings(FUZZ, max_examples=60)
@given(pos=st.tuples(BAD_VALUES, BAD_VALUES), q=QUATERNIONS)
def test_hostile_goals(node, pos, q):
    """A goal with a quaternion of norm 0 or a non-finite position is rejected; the goal stays."""
    goal = node.goal.copy()
    _prime(node, joy=0.0)
    before = sum(node.rejected.values())
    assert node.on_goal_pose((*pos, 0.0), q) is False
    assert sum(node.rejected.values()) > before
    assert np.array_equal(node.goal, goal)
    CASES["goal"] = CASES.get("goal", 0) + 1


# -- recovery after a clock fault ------------------------------------------------------------------

def _drives(node: SharedControlNode, t: float) -> float:
    node.on_odom((0.0, 0.0, 0.0), (0.0, 0.0), t - 0.05)
    node.on_joy([0.0, 1.0], t - 0.05)
    node.on_scan(_clear_scan(t - 0.05))
    return node.tick(t)[0]


@pytest.mark.parametrize("kind", ["odom", "joy", "scan"])
def test_a_message_stamped_far_ahead_is_dropped_and_does_not_lock_out_the_next(node, kind):
    """A message a day ahead is counted and dropped at the next tick, and the valid messages
    after it drive again. (Break: keep future odometry in the history, and every later
    sample is refused as older than it, while the node keeps driving on the future one.)"""
    _prime(node, joy=0.0)
    assert _drives(node, NOW) > 0.0
    if kind == "odom":
        node.on_odom((3.0, 0.0, 0.0), (0.0, 0.0), FAR)
    elif kind == "joy":
        node.on_joy([0.0, 1.0], FAR)
    else:
        node.on_scan(_clear_scan(FAR))
    cmd = node.tick(NOW + 0.1)
    assert node.rejected[f"{kind}_future"] == 1
    if kind == "odom":  # the sample before it is still fresh: the node drives from there
        assert cmd[0] > 0.0 and node.record.x == 0.0
    else:
        assert cmd == (0.0, 0.0)
    if kind == "joy":  # a clock fault on the stick latches: centred, then deflected again
        node.on_joy([0.0, 0.0], NOW + 0.15)
        node.tick(NOW + 0.2)
        assert _drives(node, NOW + 0.3) > 0.0
    else:
        assert _drives(node, NOW + 0.2) > 0.0


def test_a_clock_reset_stops_once_then_the_new_run_drives_after_a_centred_stick(node):
    """A tick before the previous one (a bag played again): zero, counted, every held sample
    dropped; the messages of the new run are taken, and after the switch-on centring the
    stick drives again. (Break: keep the samples of the old run, and the new run's older
    stamps are refused as out of order for as long as the old run had lasted.)"""
    _prime(node, joy=0.0)
    assert _drives(node, NOW) > 0.0
    assert node.tick(0.3) == (0.0, 0.0)
    assert node.rejected["tick_order"] == 1 and node.status.fault == "clock_backwards"
    node.on_odom((0.0, 0.0, 0.0), (0.0, 0.0), 0.35)
    node.on_joy([0.0, 0.0], 0.35)
    node.on_scan(_clear_scan(0.35))
    node.tick(0.4)
    assert _drives(node, 0.5) > 0.0


def test_node_harness_ran_enough_cases():
    # Runs after the generated tests (file order); fails if they were cut short.
    if sum(CASES.values()) == 0:
        pytest.skip("run with the node harness's tests (this checks their count)")
    assert sum(CASES.values()) >= MIN_CASES, CASES
    print(f"\nnode hostile harness: {sum(CASES.values())} cases: {CASES}")
