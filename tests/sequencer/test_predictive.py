"""The predictive sequencer (issue 14): minimal intervention, the footprint constraint, the
terminal stop, agreement between its CasADi solvers, and the fallback discipline."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mpcshare.execution import ExecutionLayer
from mpcshare.execution.params import ControllerParams, PlatformParams
from mpcshare.execution.plant import Unicycle, UnicycleState
from mpcshare.footprint import box_clearances
from mpcshare.sequencer.predictive import (
    PredictiveParams,
    PredictiveProblem,
    command_profile,
    rollout,
)
from mpcshare.sequencer.predictive.backends import make_solver
from mpcshare.sequencer.predictive.backends.base import PredictiveSolver
from mpcshare.sequencer.predictive.problem import (
    FACE_NORMALS,
    face_rows,
    face_values,
)
from mpcshare.sequencer.predictive.sequencer import BRAKE, SHIFTED, PredictiveSequencer
from mpcshare.world import World
from mpcshare.world._geometry import CONTACT_TOL
from mpcshare.world.obstacles import Circle

PL = PlatformParams()
EX = ExecutionLayer(PL, ControllerParams())
T = 0.1
HL, HW = 0.5 * PL.length, 0.5 * PL.width


def segment(x0, y0, x1, y1, spacing=0.01) -> np.ndarray:
    n = max(2, int(math.hypot(x1 - x0, y1 - y0) / spacing) + 1)
    return np.column_stack([np.linspace(x0, x1, n), np.linspace(y0, y1, n)])


def drive(seq: PredictiveSequencer, points: np.ndarray, human, steps: int,
          state=(0.0, 0.0, 0.0, 0.0, 0.0)):
    """A kinematic closed loop: each step's first command held by the plant; returns history."""
    x = np.array(state[:3], dtype=float)
    vel = np.array(state[3:], dtype=float)
    hist = []
    for k in range(steps):
        cmd = human(k, x) if callable(human) else human
        out = seq.step(x, vel, cmd, points=points)
        hist.append((x.copy(), out))
        st = EX.hold(UnicycleState.from_pose(x, *vel), *out.command, T).state
        x, vel = st.pose, np.array([st.v, st.omega])
    return x, vel, hist


def min_clearance(hist, points) -> float:
    poses = np.array([h[0] for h in hist])
    return float(box_clearances(poses, points, HL, HW).min())


# -- minimal intervention ---------------------------------------------------------------

@pytest.mark.parametrize("vel, human", [((0.3, 0.2), (0.3, 0.2)), ((0.0, 0.0), (0.08, -0.3)),
                                        ((0.45, -0.5), (0.5, -0.9)), ((0.0, 0.0), (0.5, 1.2))])
def test_free_space_alpha_zero_applies_the_human_command_exactly(vel, human):
    # Nothing near and alpha = 0: the human's command (reachable within the acceleration
    # limits) costs 0 and meets every constraint, so U = U_h to rounding.
    seq = PredictiveSequencer(PredictiveParams(), PL, T)
    far = segment(20.0, -1.0, 20.0, 1.0)  # beyond any reach
    for pts in (np.zeros((0, 2)), far):
        seq.reset()
        out = seq.step((1.0, 2.0, 0.7), vel, human, alpha=0.0, points=pts)
        assert not out.fallback and out.status == "solved"
        want = np.clip(human, np.subtract(vel, [PL.a_max * T, PL.alpha_max * T]),
                       np.add(vel, [PL.a_max * T, PL.alpha_max * T]))
        np.testing.assert_allclose(out.plan[0], want, atol=1e-12)
        if np.allclose(want, human):
            np.testing.assert_allclose(out.u, out.u_h, atol=1e-12)
        np.testing.assert_array_equal(out.plan[-1], 0.0)  # ends at rest


# -- the wall, the stop and the way round ----------------------------------------------

def test_wall_ahead_stick_forward_the_plan_stops_before_it():
    wall = segment(1.2, -1.5, 1.2, 1.5)
    seq = PredictiveSequencer(PredictiveParams(), PL, T)
    x, vel, hist = drive(seq, wall, (PL.v_max, 0.0), 60)
    for _, out in hist:  # every applied plan ends at rest, and is checked clear
        np.testing.assert_array_equal(out.plan[-1], 0.0)
        assert np.isfinite(out.u).all()
    # It never comes within the exact check's margin, has (nearly) stopped in front of the
    # wall, and not far from it: the plan went as far as it could.
    assert min_clearance(hist, wall) >= PredictiveParams().verify_margin
    assert x[0] + HL < 1.2 and abs(vel[0]) < 0.01
    assert x[0] + HL > 1.2 - PredictiveParams().margin - 0.02


def test_turning_the_stick_lets_it_go_round():
    wall = segment(1.2, -0.6, 1.2, 0.6)
    seq = PredictiveSequencer(PredictiveParams(), PL, T)
    x, vel, hist = drive(seq, wall, (PL.v_max, 0.0), 40)
    assert x[0] + HL < 1.2

    def pursue(k, pose):  # the person now steers for a point beyond the wall's end
        tx, ty = (1.2, 1.3) if pose[0] < 1.0 else (3.0, 1.3)
        err = math.remainder(math.atan2(ty - pose[1], tx - pose[0]) - pose[2], math.tau)
        return (0.3 * max(0.0, math.cos(err)), max(-1.2, min(1.2, 2.0 * err)))

    x2, _, hist2 = drive(seq, wall, pursue, 150, state=(*x, *vel))
    assert x2[0] > 1.8  # past the wall
    assert min_clearance(hist + hist2, wall) > 0.0


# -- the footprint constraint against the world's exact check --------------------------

def near_boundary(t: float, s: float, corner: float) -> tuple[float, float]:
    """A body-frame point ``s`` [m] outside the footprint's boundary (inside for s < 0).

    ``t`` in [0, 1) picks the nearest boundary point along the perimeter; where that is a
    corner (the last 10 % of each side's share), ``corner`` in [0, 1] turns the offset's
    direction through the corner's quarter, so the corners' round regions are drawn too.
    """
    sides = ((HL, 0.0, 1.0, 0.0, HW), (0.0, HW, 0.0, 1.0, HL),
             (-HL, 0.0, -1.0, 0.0, HW), (0.0, -HW, 0.0, -1.0, HL))
    i, f = divmod(4.0 * t, 1.0)
    cx, cy, nx, ny, half = sides[int(i) % 4]
    if f < 0.9:  # along the side, offset along its outward normal
        a = (2.0 * f / 0.9 - 1.0) * half
        return cx + nx * s - ny * a, cy + ny * s + nx * a
    # at the corner that ends the side, offset in a direction between the two normals
    ex, ey = cx - ny * half, cy + nx * half
    phi = math.atan2(ny, nx) + corner * 0.5 * math.pi
    return ex + abs(s) * math.cos(phi), ey + abs(s) * math.sin(phi)


@given(x=st.floats(-2, 2), y=st.floats(-2, 2), th=st.floats(-4, 4),
       t=st.floats(0, 1, exclude_max=True), s=st.floats(-0.05, 0.35),
       corner=st.floats(0, 1), r=st.floats(0.001, 0.3), face=st.integers(0, 3))
def test_face_constraint_never_says_free_where_the_world_says_contact(x, y, th, t, s, corner,
                                                                      r, face):
    """The optimizer's row for any face, at margin r, holding means the footprint keeps
    clear of a disc of radius r round the point: World says no contact.

    The points are drawn within 0.35 m of the footprint's boundary (sides and corners),
    where the claim is tight (they found the exact tangency, c == r, where the world counts
    the touch as contact). Break tried: face_rows' value made 0.2 m optimistic
    (``c = ... - ext + 0.2``): this fails (the uniform 5 m box it used to draw from put 2 of
    100 points that near, and passed).
    """
    bx, by = near_boundary(t, s, corner)
    c0, s0 = math.cos(th), math.sin(th)
    px, py = x + c0 * bx - s0 * by, y + s0 * bx + c0 * by
    pose = np.array([[x, y, th]])
    pts = np.array([[[px, py]]])
    c, _ = face_rows(pose, pts, np.array([[face]]), HL, HW)
    world = World([Circle(id="p", center=(px, py), radius=r)])
    corners = Unicycle(PL).footprint(pose[0])
    # A disc exactly tangent (c == r) touches, and touching within CONTACT_TOL is contact
    # by the world's rule: the row says free only beyond that.
    if c[0, 0] >= r + 2 * CONTACT_TOL:
        assert world.collides(corners) is None
        assert world.clearance(corners) > 0.0
    # and the selection's largest face value is the same test (box distance <= exact)
    best = face_values(pose, pts[0], HL, HW).max()
    assert best <= box_clearances(pose, pts[0], HL, HW)[0, 0] + 1e-12


def test_near_boundary_points_are_where_they_are_drawn():
    """The test's draw itself: a point drawn s >= 0 outside is at exact distance s; one
    drawn inside is inside, at most |s| from the boundary."""
    for t in np.linspace(0, 1, 97, endpoint=False):
        for s in (-0.04, 0.0, 0.01, 0.2):
            for corner in (0.0, 0.5, 1.0):
                bx, by = near_boundary(float(t), s, corner)
                d = box_clearances(np.zeros((1, 3)), np.array([[bx, by]]), HL, HW)[0, 0]
                if s >= 0 or 4 * t % 1 >= 0.9:
                    assert d == pytest.approx(abs(s), abs=1e-12)
                else:
                    assert -abs(s) - 1e-12 <= d <= 0.0


def test_face_rows_gradient_matches_finite_differences():
    rng = np.random.default_rng(3)
    poses = rng.uniform(-1, 1, (5, 3))
    pts = rng.uniform(-2, 2, (5, 4, 2))
    faces = rng.integers(0, 4, (5, 4))
    c, g = face_rows(poses, pts, faces, HL, HW)
    for i in range(3):
        d = np.zeros(3)
        d[i] = 1e-7
        cp, _ = face_rows(poses + d, pts, faces, HL, HW)
        np.testing.assert_allclose((cp - c) / 1e-7, g[..., i], atol=1e-5)
    assert FACE_NORMALS.shape == (4, 2)


def _edge_distance(poses, pts):
    """Brute force: (P, n) distance from each point to the four edges of each footprint."""
    c, s = np.cos(poses[:, 2])[:, None, None], np.sin(poses[:, 2])[:, None, None]
    a = np.array([[HL, -HW], [HL, HW], [-HL, HW], [-HL, -HW]])
    cx = poses[:, 0, None, None] + c * a[None, None, :, 0] - s * a[None, None, :, 1]
    cy = poses[:, 1, None, None] + s * a[None, None, :, 0] + c * a[None, None, :, 1]
    ex, ey = np.roll(cx, -1, axis=-1) - cx, np.roll(cy, -1, axis=-1) - cy
    wx, wy = pts[None, :, None, 0] - cx, pts[None, :, None, 1] - cy
    u = np.clip((wx * ex + wy * ey) / (ex * ex + ey * ey), 0.0, 1.0)
    return np.hypot(wx - u * ex, wy - u * ey).min(axis=-1)


def test_exact_check_is_the_distance_to_the_footprints_edges():
    """The exact check (box_clearances: the sequencer's, the protective stop's and the
    mediator's) is the distance to the footprint's four edges, negative inside, at points
    within 0.1 m of its boundary (corners included) where a sign or a corner error shows.
    Break tried: the corner distance without the clamp at 0 (``ox = ex``) fails it."""
    rng = np.random.default_rng(0)
    poses = np.column_stack([rng.uniform(-2, 2, (40, 2)), rng.uniform(-4, 4, 40)])
    per = 4 * (HL + HW)
    t = rng.uniform(0, per, 200)  # a point on the boundary, in the body frame ...
    bx = np.select([t < 2 * HW, t < 2 * HW + 2 * HL, t < 4 * HW + 2 * HL],
                   [np.full_like(t, HL), HL - (t - 2 * HW), np.full_like(t, -HL)],
                   -HL + (t - 4 * HW - 2 * HL))
    by = np.select([t < 2 * HW, t < 2 * HW + 2 * HL, t < 4 * HW + 2 * HL],
                   [-HW + t, np.full_like(t, HW), HW - (t - 2 * HW - 2 * HL)],
                   np.full_like(t, -HW))
    off = rng.uniform(-0.1, 0.1, (2, 200))  # ... moved up to 0.1 m either way
    for pose in poses:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        lx, ly = bx + off[0], by + off[1]
        pts = np.column_stack([pose[0] + c * lx - s * ly, pose[1] + s * lx + c * ly])
        d = box_clearances(pose[None], pts, HL, HW)[0]
        inside = (np.abs(lx) < HL) & (np.abs(ly) < HW)
        np.testing.assert_allclose(np.abs(d), _edge_distance(pose[None], pts)[0], atol=1e-12)
        assert np.all((d < 0) == inside)


# -- the solvers agree ------------------------------------------------------------------

def wall_problem(N=12, plant_substeps=10) -> PredictiveProblem:
    wall = segment(0.75, -1.0, 0.75, 1.0)
    u0 = (0.3, 0.0)
    uh = command_profile((0.5, 0.2), u0, N, T, PL)
    return PredictiveProblem(np.zeros(3), u0, rollout(np.zeros(3), uh, T)[1:], uh, wall, T, PL,
                             plant_substeps=plant_substeps)


_SQP = {"max_iter": 30, "reselect": False, "tol": 1e-7, "plant_poses": False}
#: The solvers compared: name -> (backend, options).
SOLVERS = {"sqp-daqp": ("sqp", {**_SQP, "qp": "daqp"}), "sqp-osqp": ("sqp", {**_SQP, "qp": "osqp"}),
           "ipopt": ("ipopt", {}), "sqpmethod": ("sqpmethod", {}), "fatrop": ("fatrop", {}),
           "naive": ("naive", {})}


def scipy_plan(pr: PredictiveProblem, start: np.ndarray, K: int = 8) -> np.ndarray:
    """The plan SciPy's SLSQP finds on the NumPy model, with the faces chosen at ``start``.

    Independent of the CasADi solvers: the NumPy rollout and cost of the problem, the face
    rows written here, SciPy's optimizer, finite-difference gradients.
    """
    from scipy.optimize import minimize

    from mpcshare.sequencer.predictive.backends.base import face_data

    pts, faces, lower = pr.select_points(pr.rollout(start)[1:], K)
    nrm, ext = face_data(pr, pts, faces)
    keep = np.isfinite(lower)
    lo, hi = pr.bounds()
    rate = pr.rate_limits()

    def faces_clear(z):
        x = pr.rollout(z.reshape(pr.N, 2))[1:]
        ct, st = np.cos(x[:, 2])[:, None], np.sin(x[:, 2])[:, None]
        dx, dy = pts[..., 0] - x[:, 0:1], pts[..., 1] - x[:, 1:2]
        val = nrm[..., 0] * (ct * dx + st * dy) + nrm[..., 1] * (ct * dy - st * dx) - ext
        return (val - lower)[keep]

    def rates(z):
        d = np.diff(np.vstack([pr.u0, z.reshape(pr.N, 2)]), axis=0)
        return np.concatenate([(rate - d).ravel(), (rate + d).ravel()])

    res = minimize(pr.cost, start.ravel(), method="SLSQP",
                   bounds=list(zip(lo.ravel(), hi.ravel(), strict=True)),
                   constraints=[{"type": "ineq", "fun": rates},
                                {"type": "ineq", "fun": faces_clear}],
                   options={"ftol": 1e-12, "maxiter": 200})
    assert res.success, res.message
    return res.x.reshape(pr.N, 2)


@pytest.fixture(scope="module")
def reference_costs():
    """The optimum each solver must reach, by a method independent of it.

    On the model without the plant's acceleration ramp (plant 0, smooth): SLSQP on the
    NumPy model (:func:`scipy_plan`). With the ramp (plant 10, whose |dv| clamps are not
    smooth, where finite differences stall SLSQP): the Gauss-Newton SQP with DAQP, a
    different algorithm from IPOPT's interior point, which the others are held to.
    """
    out = {}
    pr = wall_problem(plant_substeps=0)
    out[0] = pr.cost(scipy_plan(pr, pr.braking_plan()))
    pr = wall_problem(plant_substeps=10)
    ramp = (PL.a_max * T, PL.alpha_max * T, 10)
    backend, opts = SOLVERS["sqp-daqp"]
    sol = make_solver(backend, pr.N, T, 8, ramp=ramp, **opts).solve(pr, pr.braking_plan())
    assert sol.status == "solved" and pr.verify(sol.u)
    out[10] = pr.cost(sol.u)
    return out


# sqpmethod is left out with the ramp: its exact Hessian stalls on the ramp's |dv|
# (search_direction_becomes_too_small); it is not the default.
@pytest.mark.slow
@pytest.mark.parametrize("plant, name", [*((0, n) for n in SOLVERS),
                                         *((10, n) for n in ("sqp-osqp", "ipopt", "fatrop",
                                                             "naive"))])
def test_casadi_solvers_reach_the_same_plan(plant, name, reference_costs):
    """From the same safe start (the stop), so that every solver holds the same faces; on
    the model with the plant's acceleration ramp and on the one without, each solver
    reaches the optimum of a method independent of it (:func:`reference_costs`).

    Break tried: IPOPT's tolerance loosened to 1e-1 (``nlp.py``): its row fails against
    SLSQP (it passed when the reference was IPOPT itself).
    """
    pr = wall_problem(plant_substeps=plant)
    start = pr.braking_plan()
    ramp = (PL.a_max * T, PL.alpha_max * T, plant) if plant else None  # the problem's plant
    backend, opts = SOLVERS[name]
    sol = make_solver(backend, pr.N, T, 8, ramp=ramp, **opts).solve(pr, start)
    assert sol.status == "solved"
    ref = reference_costs[plant]
    assert ref > 1e-3  # the wall binds
    assert pr.cost(sol.u) == pytest.approx(ref, rel=1e-4)
    assert pr.verify(sol.u)
    assert pr.violation(sol.u) < 1e-6


# -- the fallback discipline ------------------------------------------------------------

class Raising(PredictiveSolver):
    def solve(self, problem, guess):
        raise RuntimeError("solver crashed")


def test_injected_failure_falls_back_to_the_shifted_plan_then_brakes():
    seq = PredictiveSequencer(PredictiveParams(), PL, T)
    pts = segment(3.0, -1.0, 3.0, 1.0)
    first = seq.step((0, 0, 0), (0.3, 0.0), (0.3, 0.0), points=pts)
    assert not first.fallback
    out = seq.step((0.03, 0, 0), tuple(first.plan[0]), (0.3, 0.0), points=pts,
                   fail="injected_failure")
    assert out.fallback and out.status == f"injected_failure+{SHIFTED}"
    np.testing.assert_allclose(out.plan[:-1], first.plan[1:])
    assert seq.fallbacks == 1
    seq.reset()  # no previous plan: brake within a_max
    out = seq.step((0, 0, 0), (0.4, 0.5), (0.4, 0.0), points=pts, fail="injected_failure")
    assert out.status == f"injected_failure+{BRAKE}" and seq.fallbacks == 1
    np.testing.assert_allclose(out.plan[0], [0.4 - PL.a_max * T, 0.5 - PL.alpha_max * T])


def test_a_crash_a_late_solve_and_nan_input_fall_back_with_finite_output():
    """Every fallback's output is finite: U, the command, the plan and its poses.

    Break tried: the brake plan of ``_finish`` made NaN when a problem was built (a crash or
    a late solve, not bad input): this fails at the crash's output (it used to check only
    the last, the NaN input's, and passed).
    """
    seq = PredictiveSequencer(PredictiveParams(), PL, T)
    seq.solver = Raising()
    crash = seq.step((0, 0, 0), (0.2, 0.0), (0.3, 0.0), points=np.zeros((0, 2)))
    assert crash.fallback and crash.status.startswith("error: RuntimeError")
    late = PredictiveSequencer(dataclasses.replace(PredictiveParams(), deadline=1e-12), PL, T)
    slow = late.step((0, 0, 0), (0.2, 0.0), (0.3, 0.0), points=np.zeros((0, 2)))
    assert slow.fallback and slow.status == f"late+{BRAKE}"
    bad = late.step((np.nan, 0, 0), (0.2, 0.0), (0.3, 0.0), points=np.zeros((0, 2)))
    assert bad.fallback and bad.status.startswith("nonfinite_input")
    for name, o in (("crash", crash), ("late", slow), ("nan input", bad)):
        for what in ("u", "command", "u_h", "plan", "x"):
            assert np.isfinite(getattr(o, what)).all(), (name, what)
        assert o.plan[-1].tolist() == [0.0, 0.0], name  # ends at rest
    assert seq.fallbacks == 1 and late.fallbacks == 2


def test_a_plan_that_fails_the_exact_check_is_never_applied():
    from mpcshare.sequencer.predictive.solution import PredictiveSolution

    class Through(PredictiveSolver):  # "solves" with a plan through the wall
        def solve(self, problem, guess):
            u = command_profile((0.5, 0.0), tuple(problem.u0), problem.N, T, PL)
            return PredictiveSolution(u, problem.rollout(u), "solved", 1, 0.0, "through")

    class Nan(PredictiveSolver):
        def solve(self, problem, guess):
            u = np.full((problem.N, 2), np.nan)
            return PredictiveSolution(u, np.full((problem.N + 1, 3), np.nan), "solved", 1, 0.0,
                                      "nan")

    wall = segment(1.0, -1, 1.0, 1)
    seq = PredictiveSequencer(PredictiveParams(), PL, T)
    seq.solver = Through()
    out = seq.step((0, 0, 0), (0.5, 0.0), (0.5, 0.0), points=wall)
    # cut back toward the safe start (the stop) until it passes, or a fallback
    assert seq.last_problem.verify(out.plan)
    assert out.status in ("partial_step", f"unverified+{BRAKE}")
    assert not np.allclose(out.plan, Through().solve(seq.last_problem, None).u)
    seq = PredictiveSequencer(PredictiveParams(), PL, T)
    seq.solver = Nan()
    out = seq.step((0, 0, 0), (0.5, 0.0), (0.5, 0.0), points=wall)
    assert out.fallback and out.status == f"unverified+{BRAKE}"
    assert np.isfinite(out.plan).all()


def test_params_reject_a_verify_margin_above_the_margin():
    with pytest.raises(ValueError, match="verify_margin"):
        PredictiveParams(margin=0.01, verify_margin=0.02)
