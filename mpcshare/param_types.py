"""The bounded numbers of the parameter dataclasses, written once (pydantic checks them).

Every parameter dataclass (the layers', the world's, the scene generators') declares its
fields with these, so that a scenario file's value out of range is one error at the file
boundary, worded alike for every key.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field

__all__ = ["Frac", "NonNeg", "Pos"]

#: A number > 0.
Pos = Annotated[float, Field(gt=0)]
#: A number >= 0.
NonNeg = Annotated[float, Field(ge=0)]
#: A fraction in [0, 1].
Frac = Annotated[float, Field(ge=0, le=1)]
