"""Trial functions by name: what a spec's ``trial`` names, and the name a row records.

Below both the spec reader (:mod:`mpcshare.sweep.spec`, which checks a named function
imports before a store is opened) and the executor (:mod:`mpcshare.sweep.executor`, which
calls it), so that neither imports the other.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from typing import Any

from mpcshare.runspec import RunSpec

#: A trial function: one run's summary from its :class:`~mpcshare.runspec.RunSpec`.
TrialFn = Callable[[RunSpec], dict[str, Any]]


def resolve_trial_fn(path: str) -> TrialFn:
    """Import a ``module:function`` trial function.

    Raises
    ------
    ImportError, AttributeError
        If the module or the function does not exist.
    """
    module, _, name = path.partition(":")
    obj: Any = importlib.import_module(module)
    for part in name.split("."):
        obj = getattr(obj, part)
    if not callable(obj):
        raise TypeError(f"{path} is not callable")
    return obj


def trial_fn_name(fn: TrialFn) -> str:
    """The ``module:qualname`` of a function (what trial keys and rows record)."""
    return f"{fn.__module__}:{fn.__qualname__}"
