"""Shared-control schemes by name: a named set of layer choices and parameters (issue 14).

A scenario names its scheme with the top-level key ``scheme`` (``mpcshare run ...
--scheme NAME`` and ``--set scheme=NAME`` set it too); a scenario that names none gets
:data:`DEFAULT`. ``mpcshare scenarios --schemes`` lists them and the keys each sets.

A scheme's ``settings`` are ``KEY=VALUE`` items in the ``--set`` syntax. They are applied
over the scenario file's own values and under the command line's ``--set`` (file < scheme
< ``--set``), by :func:`mpcshare.scenario.load_scenario`; ``layers`` says which mediator and
sequencer the loop steps in collaborative mode:

``paper``
    The paper's scheme exactly: VFH / VFH+ (as the scenario file says), the non-collision
    indices along a straight corridor and eq. 5's alpha, the scenario's sequencer (Riccati
    M = 1 in the paper's scenarios). The built-in paper scenarios declare it; figs. 6-9
    are drawn with it.
``predictive``
    The predictive mediator (indices along each signal's predicted path, alpha continuous)
    and the predictive sequencer (a horizon-N MPC on the unicycle that keeps the footprint
    off what the laser sees and ends every plan at rest): :mod:`mpcshare.predictive`.
``paper-stick``
    The paper's layers with the fix of its limitation (sec. 2.4, fig. 9): VFH+ with its
    human-direction term, read from where the stick points
    (``experiments/fig9_limitation.py``).
``collaborative``
    The default. The predictive layers yielding to the person (issue 21,
    :mod:`mpcshare.collaborative`): the ANM's detour on the free side nearest the stick,
    never on a side the person steered away from; a safety filter round U_h where it has
    none.

In modes ``human`` and ``anm`` (the agents alone) every scheme steps the paper's layers:
there is nothing to share.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from mpcshare.errors import InputError


@dataclass(frozen=True)
class Scheme:
    """A shared-control scheme.

    Attributes
    ----------
    name : str
        Its name (the scenario key ``scheme``).
    description : str
        One line for ``mpcshare scenarios --schemes``.
    layers : {"paper", "predictive"}
        Which mediator and sequencer collaborative mode steps.
    settings : tuple of str
        ``KEY=VALUE`` items applied over the scenario file, under ``--set``.
    """

    name: str
    description: str
    layers: Literal["paper", "predictive"]
    settings: tuple[str, ...] = ()


SCHEMES: dict[str, Scheme] = {
    s.name: s for s in (
        Scheme("paper", "the paper's scheme exactly (VFH, eq. 5, the scenario's sequencer)",
               "paper"),
        Scheme("predictive", "indices along predicted paths, continuous alpha, horizon-N "
               "MPC keeping the footprint off the laser's points, plans ending at rest",
               "predictive"),
        Scheme("paper-stick", "the paper's layers with its limitation fixed: VFH+, "
               "mu_human = 5 on the stick's direction", "paper",
               ("anm.vfh.method=vfh+", "anm.vfh.mu_human=5", "anm.human_direction=stick")),
        Scheme("collaborative", "the predictive layers yielding to the person: the ANM's "
               "detour on the free side nearest the stick, never on a side the person "
               "steered away from; a safety filter round U_h where it has none",
               "predictive", ("predictive.yield_person=true", "predictive.anm_search=0")),
    )
}

#: The scheme of a scenario that names none.
DEFAULT = "collaborative"


def scheme_names() -> list[str]:
    """The registered schemes' names."""
    return list(SCHEMES)


def get_scheme(name: str, where: str = "scheme") -> Scheme:
    """The scheme called ``name``; an unknown name is an :class:`InputError` at ``where``."""
    try:
        return SCHEMES[name]
    except (KeyError, TypeError):
        raise InputError("(scheme)", where, f"unknown scheme {name!r} (known: "
                         f"{', '.join(SCHEMES)})") from None


def settings_of(name: Any) -> tuple[str, ...]:
    """The settings of the scheme ``name``; none for an unknown name or a non-string.

    (The scenario model reports a bad ``scheme`` value; this only says what to apply.)
    """
    scheme = SCHEMES.get(name) if isinstance(name, str) else None
    return scheme.settings if scheme is not None else ()


def scheme_of(doc: dict[str, Any], overrides: list[str] | tuple[str, ...] = ()) -> Any:
    """The scheme a document runs: the last ``scheme=`` override, its key, or the default."""
    name = doc.get("scheme", DEFAULT)
    for item in overrides:
        key, sep, value = item.partition("=")
        if sep and key.strip() == "scheme":
            name = value.strip().strip("\"'")
    return name
