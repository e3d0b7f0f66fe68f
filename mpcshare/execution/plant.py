"""The unicycle plant: state, speed and acceleration limits, exact arc integration, footprint.

The platform is a differential-drive (unicycle) vehicle with pose ``(x, y, theta)`` in the
world frame and velocities ``(v, omega)``:

    x' = v cos(theta),  y' = v sin(theta),  theta' = omega.

A command ``(v_cmd, omega_cmd)`` is held over a step ``dt``; the velocity reached is the
command limited first by the accelerations (``|v+ - v| <= a_max dt``,
``|omega+ - omega| <= alpha_max dt``) and then by the speeds (``|v+| <= v_max``,
``|omega+| <= omega_max``), and the pose moves along the exact arc of ``(v+, omega+)``.
The heading is integrated continuously (not wrapped), so that ``X(k) + U(k)`` built by the
upper layers never meets a 2 pi jump; wrap it with :func:`mpcshare._angles.wrap_angle`
where a pose is shown or compared.

Collision and fall are checked against a duck-typed ``world`` with
``world.collides(corners (4, 2)) -> id | None`` and ``world.hole_at(points (n, 2)) -> id | None``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np

from mpcshare.execution.params import PlatformParams

__all__ = ["Unicycle", "UnicycleState", "WorldLike", "arc_displacement"]


@dataclass(frozen=True, slots=True)
class UnicycleState:
    """State of the unicycle.

    Attributes
    ----------
    x, y : float
        Position of the reference point (the wheel axle's midpoint) in [m].
    theta : float
        Heading in [rad], continuous (not wrapped).
    v : float
        Forward speed in [m/s] (negative: reversing).
    omega : float
        Turn rate in [rad/s], counter-clockwise positive.
    """

    x: float = 0.0
    y: float = 0.0
    theta: float = 0.0
    v: float = 0.0
    omega: float = 0.0

    @property
    def pose(self) -> np.ndarray:
        """The pose ``[x, y, theta]`` as a (3,) array in [m, m, rad]."""
        return np.array([self.x, self.y, self.theta])

    @classmethod
    def from_pose(cls, pose: Any, v: float = 0.0, omega: float = 0.0) -> UnicycleState:
        """A state at ``pose`` (3,) [m, m, rad] moving with ``v`` [m/s], ``omega`` [rad/s]."""
        x, y, th = (float(p) for p in pose)
        return cls(x, y, th, float(v), float(omega))


class WorldLike(Protocol):
    """What the plant needs of a world (implemented by :mod:`mpcshare.world`)."""

    def collides(self, corners: np.ndarray) -> str | None:
        """Id of a positive obstacle the polygon ``corners`` (4, 2) [m] meets, or None."""
        ...

    def hole_at(self, points: np.ndarray) -> str | None:
        """Id of a hole under any of ``points`` (n, 2) [m], or None."""
        ...


def sinc(x: float, scale: float = 1.0) -> float:
    """``scale * sin(x) / x`` (unnormalised sinc), its series ``1 - x^2 / 6`` below 1e-4.

    The chord of an arc of length ``L`` and heading change ``2 x`` is ``sinc(x, L)``: every
    arc in the package (the plant, the controller's reference, the human's increment and its
    inverse) uses this one function. The series' error is below 1e-18 there. ``scale`` is
    multiplied in before the division (``(scale sin x) / x``), as the hot loops of the
    plant and the controller always rounded it; ``sinc(x)`` is exactly ``sin(x) / x``.
    """
    if -1e-4 < x < 1e-4:
        return scale * (1.0 - x * x / 6.0)
    return scale * math.sin(x) / x


def footprint_corners(pose: Any, length: float, width: float) -> np.ndarray:
    """Corners of a ``length`` x ``width`` rectangle centred on ``pose``, aligned with it.

    Parameters
    ----------
    pose : (3,) array_like
        ``(x, y, theta)`` in [m, m, rad].
    length, width : float
        Along and across the heading, in [m].

    Returns
    -------
    np.ndarray
        (4, 2) corners in [m], counter-clockwise from the front-right corner.
    """
    hl, hw = 0.5 * length, 0.5 * width
    return body_to_world(np.array([[hl, -hw], [hl, hw], [-hl, hw], [-hl, -hw]]), pose)


def body_to_world(body: np.ndarray, pose: Any) -> np.ndarray:
    """Points (n, 2) in the body frame of ``pose`` (3,) [m, m, rad] as world points [m]."""
    x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
    c, s = math.cos(th), math.sin(th)
    rot = np.array([[c, s], [-s, c]])  # row vectors: p_world = p_body @ R(theta)^T
    return body @ rot + np.array([x, y])


def arc_displacement(
    theta: float, v: float, omega: float, dt: float
) -> tuple[float, float, float]:
    """Exact pose change of a unicycle moving with constant ``(v, omega)`` for ``dt``.

    The chord of the arc has length ``v dt sinc(omega dt / 2)`` and direction
    ``theta + omega dt / 2``; this form is exact for every ``omega`` and has the straight
    line ``(v dt cos theta, v dt sin theta, 0)`` as its ``omega -> 0`` limit.

    Parameters
    ----------
    theta : float
        Heading at the start in [rad].
    v : float
        Forward speed in [m/s].
    omega : float
        Turn rate in [rad/s].
    dt : float
        Duration in [s].

    Returns
    -------
    (dx, dy, dtheta) : tuple of float
        Displacement in the world frame in [m, m, rad].
    """
    half = 0.5 * omega * dt
    chord = v * dt * sinc(half)
    phi = theta + half
    return chord * math.cos(phi), chord * math.sin(phi), omega * dt


def _limited(cmd: float, now: float, step: float, bound: float) -> float:
    """``cmd`` within ``step`` of ``now`` (the acceleration limit), then within +/- ``bound``."""
    if cmd > now + step:
        cmd = now + step
    elif cmd < now - step:
        cmd = now - step
    if cmd > bound:
        return bound
    if cmd < -bound:
        return -bound
    return cmd


def _advance(
    x: float, y: float, th: float, v: float, w: float, v_cmd: float, w_cmd: float,
    dt: float, dv: float, dw: float, v_max: float, w_max: float,
) -> tuple[float, float, float, float, float]:
    """One plant step on plain floats: acceleration limits, speed limits, exact arc.

    ``dv = a_max dt`` and ``dw = alpha_max dt`` are the largest velocity changes in the
    step. Shared by :meth:`Unicycle.step` and the controller's inner loop.
    """
    v_cmd = _limited(v_cmd, v, dv, v_max)
    w_cmd = _limited(w_cmd, w, dw, w_max)
    half = 0.5 * w_cmd * dt
    chord = sinc(half, v_cmd * dt)
    phi = th + half
    return (x + chord * math.cos(phi), y + chord * math.sin(phi), th + 2.0 * half,
            v_cmd, w_cmd)


class Unicycle:
    """A unicycle plant with speed and acceleration limits and a rectangular footprint.

    Parameters
    ----------
    params : PlatformParams
        Limits and geometry of the platform.

    Notes
    -----
    Fall check. ``params.fall_check = "wheels"`` (the default) reports a fall as soon as any
    of the four wheel contact points (:meth:`wheel_points`) is over a hole: a wheelchair
    tips, or at least a wheel drops and the platform is stuck, the moment one wheel loses
    the floor, long before its centre is over the edge. ``"centre"`` (only the reference
    point over a hole) is the lenient alternative, which lets half the platform hang over
    a drop-off; it is kept for comparison with simulators that treat the robot as a point.
    """

    def __init__(self, params: PlatformParams) -> None:
        self.params = params
        bl, bw = 0.5 * params.wheel_base, 0.5 * params.wheel_track
        self._wheels = np.array([[bl, -bw], [bl, bw], [-bl, bw], [-bl, -bw]])

    def step(self, state: UnicycleState, v_cmd: float, omega_cmd: float,
             dt: float) -> UnicycleState:
        """Hold ``(v_cmd, omega_cmd)`` for ``dt`` and return the next state.

        Parameters
        ----------
        state : UnicycleState
            State at the start of the step.
        v_cmd : float
            Commanded forward speed in [m/s].
        omega_cmd : float
            Commanded turn rate in [rad/s].
        dt : float
            Step duration in [s], > 0.

        Returns
        -------
        UnicycleState
            The state after ``dt``: velocities limited by acceleration, then by speed; pose
            moved along the exact arc of the limited velocities.
        """
        p = self.params
        x, y, th, v, w = _advance(
            state.x, state.y, state.theta, state.v, state.omega, float(v_cmd),
            float(omega_cmd), dt, p.a_max * dt, p.alpha_max * dt, p.v_max, p.omega_max,
        )
        return UnicycleState(x, y, th, v, w)

    def footprint(self, pose: Any) -> np.ndarray:
        """Corners of the rectangular footprint at ``pose`` (3,) [m, m, rad].

        Returns
        -------
        np.ndarray
            (4, 2) corners in [m], counter-clockwise from the front-right: the rectangle
            ``length`` x ``width`` centred on the reference point, aligned with the heading.
        """
        return footprint_corners(pose, self.params.length, self.params.width)

    def wheel_points(self, pose: Any) -> np.ndarray:
        """Wheel contact points at ``pose`` (3,) [m, m, rad].

        Returns
        -------
        np.ndarray
            (4, 2) points in [m], at ``(+-wheel_base / 2, +-wheel_track / 2)`` in the body
            frame, in the footprint's order (front-right, front-left, rear-left, rear-right).
        """
        return body_to_world(self._wheels, pose)

    def fell(self, world: WorldLike, pose: Any) -> str | None:
        """Id of the hole the platform falls into at ``pose``, or None.

        With ``fall_check = "wheels"`` any wheel contact point over a hole is a fall; with
        ``"centre"`` only the reference point counts (see the class notes).
        """
        if self.params.fall_check == "wheels":
            pts = self.wheel_points(pose)
        else:
            pts = np.array([[float(pose[0]), float(pose[1])]])
        return world.hole_at(pts)

    def collided(self, world: WorldLike, pose: Any) -> str | None:
        """Id of a positive obstacle the footprint at ``pose`` meets, or None."""
        return world.collides(self.footprint(pose))
