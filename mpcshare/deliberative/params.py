"""Parameters of the deliberative layer: VFH / VFH+, the ANM and the mediator."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated, Literal

from pydantic import ConfigDict, Field

from mpcshare.param_types import Frac, NonNeg, Pos


@dataclass(frozen=True)
class VFHParams:
    """VFH (Borenstein & Koren 1991) and VFH+ (Ulrich & Borenstein 1998).

    Defaults follow the two papers where they give a value (0.1 m cells, a 33 x 33 active
    window, 5 deg sectors, s_max = 18, l = 5, HIMM +3/-1 in [0, 15], mu = 5, 2, 2). The
    others are ours, chosen for the paper's scenarios (a 0.55 m wide platform, a 0.65 m
    doorway, a 361-beam laser over 180 deg), and justified below.

    Attributes
    ----------
    method : {"vfh", "vfh+"}
        Which of the two the ANM uses.
    cell_size : float
        Certainty-grid cell size in [m] (B&K: 0.1 m).
    window_size : int
        Active window side w_s in cells, odd (B&K: 33, i.e. 3.3 m).
    grid_size : int
        Side of the certainty grid in cells, odd, >= ``window_size``. The grid follows the
        robot by integer cell shifts; cells that leave it are forgotten. 41 cells (4.1 m)
        keep a 0.4 m memory ring around the active window while the HIMM rays stay short
        (their cost grows with the grid's half-side).
    sectors : int
        Number n of polar sectors (72: alpha = 5 deg each). Sector k is centred on the
        world angle k * alpha.
    a : float
        Magnitude constant of the obstacle vectors (>= 1, dimensionless). VFH:
        m = c^2 (a - b d) with a - b d_max = 0; VFH+: m = c^2 (a - b d^2) with
        a - b d_max^2 = 1; d_max = sqrt(2) (w_s - 1) / 2 * cell_size is the window's corner.
        a = 2: a cell next to the robot weighs twice one at the window's edge (VFH+).
    threshold : float
        VFH threshold on the smoothed histogram h' (a sector is free when h' < threshold).
        The smoothing spreads a cell over +-l sectors: with a = 2 and l = 5 one fully
        certain cell (c = 15) at distance d gives at most 245 (1 - d / d_max) in its own
        sector. 300 is above any single cell, so a sector is blocked by obstacle density,
        as B&K intend: a wall, or an object two cells wide or more, within about 1.5 m
        (a 1.2 m room still shows its 0.7 m door as a valley). Isolated cells and
        noise never block.
    s_max : int
        Wide-valley width in sectors (B&K: 18, i.e. 90 deg). A valley of more than s_max
        sectors is wide: steer s_max / 2 sectors from its near border.
    smoothing : int
        Half-width l of the VFH smoothing window in sectors, weights l + 1 - |i| over
        2 l + 1 (B&K: 5).
    robot_radius : float
        VFH+ robot radius r_r in [m]. 0.2 m, less than the platform's half-width (0.275 m)
        on purpose: with 0.1 m cells an obstacle is located to within half a cell, and the
        0.65 m doorway must still show a free 5 deg sector when the platform faces it
        (free cone half-width (0.325 - 0.05 - r_r - d_s) / d = 3 deg at d = 1 m). The
        footprint's clearance is the mediator's business (its swept corridor is exact).
    safety_distance : float
        VFH+ safety distance d_s in [m]; obstacles are enlarged by r_rs = r_r + d_s.
    tau_low, tau_high : float
        VFH+ hysteresis thresholds of the binary histogram on H^p (tau_low <= tau_high).
        With a = 2 a cell weighs c^2 to 2 c^2: tau_high = 100 blocks with one cell of
        certainty >= 11 at the window's edge or >= 8 next to the robot; tau_low = 50
        frees a sector only when its evidence has clearly decayed.
    mu_target, mu_heading, mu_previous : float
        VFH+ cost weights mu1, mu2, mu3 (mu1 > mu2 + mu3 for a goal-oriented robot).
    mu_human : float
        Our weight on the human's commanded direction (0: plain VFH+); how that direction is
        read from U_h is ``ANMParams.human_direction``.
    c_max : int
        Largest certainty value (HIMM: 15).
    himm_increment, himm_decrement : int
        HIMM: the cell of a range reading's hit gains ``himm_increment``; each cell along
        its ray loses ``himm_decrement`` (B&K: 3 and 1).
    occupied : int
        Certainty at or above which a cell counts as an obstacle for the VFH+ masked
        histogram (3: hit once and not cleared since).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    method: Literal["vfh", "vfh+"] = "vfh+"
    cell_size: Annotated[float, Field(ge=0.01)] = 0.1  # [m]; finer: grids of 1e6+ cells
    window_size: Annotated[int, Field(ge=5, le=201)] = 33
    grid_size: Annotated[int, Field(ge=5, le=401)] = 41
    sectors: Annotated[int, Field(ge=8, le=720)] = 72
    a: Annotated[float, Field(ge=1)] = 2.0
    threshold: NonNeg = 300.0
    s_max: Annotated[int, Field(ge=1)] = 18
    smoothing: Annotated[int, Field(ge=0)] = 5
    robot_radius: Pos = 0.2
    safety_distance: NonNeg = 0.02
    tau_low: NonNeg = 50.0
    tau_high: NonNeg = 100.0
    mu_target: NonNeg = 5.0
    mu_heading: NonNeg = 2.0
    mu_previous: NonNeg = 2.0
    mu_human: NonNeg = 0.0
    c_max: Annotated[int, Field(ge=1, le=10000)] = 15
    himm_increment: Annotated[int, Field(ge=1)] = 3
    himm_decrement: Annotated[int, Field(ge=0)] = 1
    occupied: Annotated[int, Field(ge=1)] = 3

    def __post_init__(self) -> None:
        if self.window_size % 2 != 1:
            raise ValueError(f"window_size: must be odd, got {self.window_size}")
        if self.grid_size % 2 != 1:
            raise ValueError(f"grid_size: must be odd, got {self.grid_size}")
        if self.grid_size < self.window_size:
            raise ValueError(
                f"grid_size: must be >= window_size ({self.window_size}), got {self.grid_size}"
            )
        if self.tau_low > self.tau_high:
            raise ValueError(f"tau_low: must be <= tau_high ({self.tau_high}), got {self.tau_low}")
        if 2 * self.smoothing + 1 > self.sectors:
            raise ValueError(f"smoothing: window 2 l + 1 exceeds sectors ({self.sectors})")


@dataclass(frozen=True)
class ANMParams:
    """The autonomous navigation module (paper sec. 3.1.1).

    Attributes
    ----------
    v_nominal : float
        Speed in [m/s] when the ANM drives alone toward the destination.
    target : {"human", "destination"}
        Target direction of the ANM's VFH in collaboration. ``"human"`` (default): the
        human's direction of motion, so that with no danger U_c is close to U_h (paper
        sec. 2.3: "in the absence of any danger, the ANM should generate a control signal
        U_c close to U_h"). ``"destination"``: the bearing to the goal. Alone, the ANM
        always aims at the destination.
    human_direction : {"motion", "stick"}
        How the human's commanded direction, VFH+'s ``mu_human`` term (and VFH's
        tie-break), is read from U_h. ``"motion"`` (default): the direction of U_h's
        position step, theta + omega_h T / 2, which a turn of the stick hardly moves in one
        period. ``"stick"``: the direction the joystick is pushed to, relative to the
        heading, theta + atan2(omega_h / omega_max, v_h / v_max), with v_h [m/s] and
        omega_h [rad/s] the command U_h integrates (a wheelchair user's stick pushed
        forward-right means "go forward-right"). The target direction (``target``) is the
        motion's in both cases.
    vfh : VFHParams
        Its obstacle-avoidance direction finder.
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    v_nominal: Pos = 0.3
    target: Literal["human", "destination"] = "human"
    human_direction: Literal["motion", "stick"] = "motion"
    vfh: VFHParams = VFHParams()


@dataclass(frozen=True)
class MediatorParams:
    """Non-collision index and arbitration (paper eqs. 2-5).

    The defaults are for the paper's scenarios: a 0.55 m x 0.65 m platform at about
    0.3 m/s, T = 0.1 s, a 0.65 m doorway.

    Attributes
    ----------
    C : float
        Decreasing rate of P = exp(-C/d) in [m]. With P0 = 0.6 the correction phase starts
        when the free distance falls below d0 = -C / ln(P0) = 0.98 m, about 3 s ahead at
        0.3 m/s: time for the ANM to steer round a 0.4 m box with omega_max = 1.2 rad/s.
        Near contact it drives alpha to 1: with d_c at the look-ahead, alpha = 0.82 at
        d_h = 0.3 m and 0.99 at d_h = 0.1 m.
    P0 : float
        Minimum non-collision index of the supervision phase (supervision when P_h > P0).
        It must stay below P(lookahead) = exp(-C / lookahead) = 0.85, or every motion would
        be corrected even in free space. At the phase switch alpha jumps to
        P_c / (P0 + P_c), about 0.59 with a free U_c (eq. 5 is discontinuous there).
    lookahead : float
        Cap on the free distance d in [m]: 3 m, 10 s at 0.3 m/s, well inside the laser's
        8 m; beyond it an obstacle does not matter to the arbitration.
    margin : float
        Lateral margin added to each side of the footprint's swept corridor in [m]:
        0.02 m, so that the corridor (0.59 m) still fits the 0.65 m doorway with 3 cm to
        spare each side when the platform is centred and aligned (laser noise is 5 mm).
    """

    __pydantic_config__ = ConfigDict(extra="forbid")
    C: Pos = 0.5
    P0: Frac = 0.6
    lookahead: Pos = 3.0
    margin: NonNeg = 0.02
