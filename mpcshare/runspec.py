"""What to run: :class:`RunSpec`, the one way every entry point builds its loop.

``mpcshare run``, ``drive``, ``replay``, the Gymnasium environment and every sweep trial
function describe a run as a :class:`RunSpec` and get their loop from
:meth:`RunSpec.make_loop`, so they load, override, validate and report bad input the same
way::

    from mpcshare.runspec import RunSpec

    res = RunSpec("paper-obstacles", mode="human", seed=3,
                  overrides=("sim.t_max=10",), backend="osqp", horizon=5).make_loop().run()

Bad input is one :class:`~mpcshare.errors.InputError` (``FILE: KEY: message``), mapped here
once for every entry point: the scenario file's own errors name the file, ``--set``
overrides name ``--set`` and the key, and the arguments name themselves
(``argument: --mode``, ``--sequencer``, ``--horizon``, ``--scheme``). An unknown or
uninstalled sequencer backend is always ``argument: --sequencer`` (naming the pip
requirement).
"""

from __future__ import annotations

import json
import numbers
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from mpcshare.errors import InputError
from mpcshare.human import HumanSource
from mpcshare.loop import Loop
from mpcshare.modes import MODES
from mpcshare.scenario import (
    Scenario,
    apply_overrides,
    load_scenario,
    override_error_key,
    scheme_items,
    validate_scenario,
    validation_to_input_error,
)
from mpcshare.schemes import SCHEMES, get_scheme
from mpcshare.sequencer import BackendNotFound

__all__ = ["RunSpec"]

#: The arguments a RunSpec sets in the scenario document: field -> (dotted key, flag).
_ARGUMENT_KEYS = {
    "backend": ("sequencer.backend", "--sequencer"),
    "horizon": ("sequencer.horizon", "--horizon"),
}


@dataclass(frozen=True)
class RunSpec:
    """One run of the closed loop, described as data (picklable: a sweep ships it).

    Attributes
    ----------
    scenario : str, Path or Scenario
        A built-in name, a TOML file, or an already loaded :class:`~mpcshare.scenario.Scenario`.
    mode : {"collaborative", "human", "anm"}
        Who drives (:mod:`mpcshare.modes`).
    seed : int
        Seeds the laser's noise and the human model.
    overrides : tuple of str
        ``--set``-style ``KEY=VALUE`` items, applied in order and validated by the
        scenario model (for a loaded scenario as for a file).
    backend : str, optional
        The sequencer's backend (``riccati``, ``osqp``, ``qpsolvers:NAME``, ...); None keeps
        the scenario's. Set as ``sequencer.backend`` after the overrides.
    horizon : int, optional
        The sequencer's horizon M; None keeps the scenario's. Set as ``sequencer.horizon``
        after the overrides, and validated as the scenario file's value would be.
    scheme : str, optional
        The shared-control scheme (:mod:`mpcshare.schemes`), the scenario's top-level
        ``scheme`` key; None keeps the scenario's. Its settings apply over the scenario's
        own values and under the overrides (file < scheme < ``--set``; a ``scheme=NAME``
        override still names the scheme).
    """

    scenario: str | Path | Scenario
    mode: str = "collaborative"
    seed: int = 0
    overrides: tuple[str, ...] = field(default=())
    backend: str | None = None
    horizon: int | None = None
    scheme: str | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "overrides", tuple(str(o) for o in self.overrides))

    @property
    def source(self) -> str:
        """The scenario as the spec names it (a name or a path; the file of a loaded one)."""
        sc = self.scenario
        return sc.source if isinstance(sc, Scenario) else str(sc)

    def load(self) -> Scenario:
        """The validated scenario with the overrides and the arguments applied.

        Raises
        ------
        InputError
            The first problem: the file's own (naming the file), an override's (naming
            ``--set`` and its key), or an argument's (``argument: --horizon`` ...).
        """
        if self.mode not in MODES:
            raise InputError("argument", "--mode", f"must be one of {', '.join(MODES)}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, numbers.Integral) \
                or self.seed < 0:
            raise InputError("argument", "--seed", f"must be an integer >= 0, got {self.seed!r}")
        overrides = self.overrides
        if self.scheme is not None:
            if self.scheme not in SCHEMES:
                raise InputError("argument", "--scheme", f"unknown scheme {self.scheme!r} "
                                 f"(known: {', '.join(SCHEMES)})")
            overrides = (f"scheme={self.scheme}", *overrides)
        sc = self.scenario
        if not isinstance(sc, Scenario):
            sc = load_scenario(sc, overrides)
        elif overrides:
            doc = apply_overrides(_document(sc), scheme_items(_document(sc), overrides))
            doc = apply_overrides(doc, overrides)
            try:
                sc = _validated(doc, sc.source, "--set")
            except InputError as e:
                raise InputError("--set", override_error_key(e.key, doc, overrides),
                                 e.message) from None
        args = [(key, flag, getattr(self, name)) for name, (key, flag) in _ARGUMENT_KEYS.items()
                if getattr(self, name) is not None]
        if not args:
            return sc
        _refuse_paper_sequencer_args(sc, self.mode, [flag for _, flag, _ in args])
        doc = _document(sc)
        for key, _, value in args:
            node = doc
            *parents, last = key.split(".")
            for part in parents:
                node = node.setdefault(part, {})
            node[last] = value
        try:
            return _validated(doc, sc.source, None)
        except InputError as e:
            flag = next((f for k, f, _ in args if e.key == k or e.key.startswith(k + ".")),
                        "(scenario)")
            raise InputError("argument", flag, e.message) from None

    def make_loop(self, human: HumanSource | None = None) -> Loop:
        """The :class:`~mpcshare.loop.Loop` of this run (``human`` replaces the human model).

        Raises
        ------
        InputError
            Bad input (see :meth:`load`); an unknown or uninstalled backend is
            ``argument: --sequencer``; any other problem the layers find in the scenario
            names the scenario's file and ``(scenario)``.
        """
        sc = self.load()
        try:
            return Loop(sc, mode=self.mode, seed=int(self.seed), human=human)
        except BackendNotFound as e:  # names the pip requirement, and where it was asked
            if self.backend is not None:
                raise InputError("argument", "--sequencer", str(e)) from None
            if any(o.split("=", 1)[0].strip() == "sequencer.backend" for o in self.overrides):
                raise InputError("--set", "sequencer.backend", str(e)) from None
            raise InputError(sc.source, "sequencer.backend", str(e)) from None
        except (ImportError, KeyError, ValueError) as e:
            raise InputError(sc.source, "(scenario)", str(e)) from None

    def describe(self) -> dict[str, Any]:
        """The spec as plain data (a loaded scenario by its name and file)."""
        sc = self.scenario
        return {
            "scenario": (f"{sc.name} ({sc.source})" if isinstance(sc, Scenario) else str(sc)),
            "mode": self.mode, "seed": int(self.seed), "overrides": list(self.overrides),
            "backend": self.backend, "horizon": self.horizon, "scheme": self.scheme,
        }


#: What sets the predictive sequencer, for the error that refuses the paper sequencer's flags.
_PREDICTIVE_KEYS = {
    "--horizon": "its horizon is --set predictive.horizon=N",
    "--sequencer": "its solver is --set predictive.solver=sqp|ipopt|sqpmethod "
                   "(and the QP inside sqp --set predictive.qp=daqp|osqp)",
}


def _refuse_paper_sequencer_args(sc: Scenario, mode: str, flags: list[str]) -> None:
    """Refuse ``--horizon`` / ``--sequencer`` where the paper's sequencer does not run.

    In collaborative mode a scheme with predictive layers steps the predictive MPC, not the
    sequencer those flags set: taken silently, they would change nothing but the summary.
    """
    if mode != "collaborative" or get_scheme(sc.scheme).layers != "predictive":
        return
    flag = flags[0]
    raise InputError("argument", flag, f"the {sc.scheme} scheme runs the predictive "
                     f"sequencer, which {flag} does not set: {_PREDICTIVE_KEYS[flag]}")


def _document(sc: Scenario) -> dict[str, Any]:
    """A validated scenario as a plain document that validates back to it."""
    return json.loads(json.dumps(sc.model_dump(mode="python"), default=_plain))


def _plain(o: Any) -> Any:
    if isinstance(o, Path):
        return str(o)
    if hasattr(o, "tolist"):
        return o.tolist()
    raise TypeError(f"{type(o).__name__} is not plain data")


def _validated(doc: dict[str, Any], source: str, file: str | None) -> Scenario:
    """Validate ``doc``; errors name ``file`` (or the scenario's ``source``) and the key."""
    try:
        sc = validate_scenario(doc)  # strict, as a file is
    except ValidationError as e:
        err = validation_to_input_error(source, e, doc)
        raise InputError(file or source, err.key, err.message) from None
    sc._source = source
    return sc
