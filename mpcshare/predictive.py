"""The predictive scheme's mediator and sequencer behind one ``step`` (issue 14).

Glue between the layers, as :mod:`mpcshare.loop` is: the deliberative layer's ANM gives
the VFH direction theta_c; :class:`~mpcshare.deliberative.predictive.PredictiveMediator`
measures the indices along the predicted paths and slews alpha;
:class:`~mpcshare.sequencer.predictive.sequencer.PredictiveSequencer` plans and checks.
"""

from __future__ import annotations

import math
from dataclasses import replace

from mpcshare.deliberative.predictive import STICK_AT_REST, Escape, PredictiveMediator
from mpcshare.scenario import Scenario
from mpcshare.sequencer import SequencerStep
from mpcshare.sequencer.predictive.sequencer import PredictiveSequencer


class PredictiveLayer:
    """The predictive scheme's mediator and sequencer behind one ``step`` (issue 14).

    It takes the deliberative layer's output (the ANM's direction theta_c) and returns it
    with the predictive mediator's indices and alpha in place of eq. 5's, and the
    sequencer's step as a :class:`~mpcshare.sequencer.SequencerStep`.
    """

    def __init__(self, scenario: Scenario, T: float) -> None:
        sc = scenario
        self.mediator = PredictiveMediator(sc.mediator, sc.predictive, sc.platform, T)
        self.sequencer = PredictiveSequencer(sc.predictive, sc.platform, T,
                                             sc.controller.substeps)
        self.escape = Escape(sc.predictive, T)
        self.escape_speed = sc.predictive.escape_speed
        self.platform = sc.platform
        self.v_nominal = sc.anm.v_nominal
        self.last_mediator = None
        #: The applied plan's poses X(0..N) of every step, (N + 1, 3) each (for figures),
        #: kept while :attr:`keep_plans` (a node that runs for hours turns it off).
        self.plans: list = []
        self.keep_plans = True

    def reset(self) -> None:
        """Forget alpha, the plan and the memory."""
        self.mediator.reset()
        self.sequencer.reset()
        self.escape.reset()
        self.plans = []

    def step(self, d, pose, vel, human, u_h, scan, fail):
        """(deliberative output with the predictive alpha, SequencerStep)."""
        theta_c = float("nan") if d.blocked else float(d.theta_c)
        med = self.mediator.step(pose, human, theta_c, d.anm.points, self.escape.floor)
        self.last_mediator = med
        theta_c = med.direction  # VFH's, or the footprint's way where that is blocked
        # The ANM goes at the human's speed (the paper's rule), or, while the person turns
        # the platform on the spot, at the nominal speed scaled by the stick's deflection:
        # they want to go somewhere, and alpha says who chooses the way.
        pl = self.platform
        stick = min(1.0, math.hypot(human[0] / pl.v_max, human[1] / pl.omega_max))
        speed = max(abs(float(human[0])), stick * self.v_nominal)
        anm = (speed, theta_c)
        # Its forward path blocked at once, or the platform stalled: the ANM backs out,
        # turning toward theta_c (straight back when VFH has no direction), see
        # deliberative.predictive.Escape.
        if self.escape.step(pose, vel, med.d_c, not math.isfinite(theta_c),
                            stick >= STICK_AT_REST):
            back = theta_c if math.isfinite(theta_c) else float(pose[2])
            anm = (-min(speed, self.escape_speed), back)
        ps = self.sequencer.step(pose, vel, human, anm, med.alpha, scan=scan, fail=fail)
        if self.keep_plans:
            self.plans.append(ps.x)
        # the mediated increment: the reference's first stage, X_m(1) - X(0)
        d = replace(d, alpha=med.alpha, phase=med.phase, p_h=med.p_h, p_c=med.p_c,
                    d_h=med.d_h, d_c=med.d_c, u_m=ps.x_ref[0] - pose)
        return d, SequencerStep(ps.u, ps.u - u_h, ps.status, ps.solve_us, ps.fallback,
                               ps.command)
