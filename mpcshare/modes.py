"""Who drives a run: the one definition of the modes every entry point accepts.

``collaborative`` is the paper's scheme (the human and the ANM, weighted by alpha);
``human`` the human's signal alone (alpha = 0); ``anm`` the ANM alone toward the
destination, at its nominal speed (no human at the stick).
"""

from __future__ import annotations

from typing import Literal, get_args

#: A mode, as a type (the sweep spec's pydantic model validates with it).
Mode = Literal["collaborative", "human", "anm"]

#: The modes, in the order ``--help`` lists them.
MODES: tuple[str, ...] = get_args(Mode)
