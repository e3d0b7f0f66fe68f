"""Test-suite settings shared by every folder (pytest reads this file before any test).

Hypothesis runs without deadlines (a busy machine must not fail a test that a quiet one
passes) and derandomised: the same examples on every run and every machine, so a failure
in CI reproduces from a fresh clone, and no example database carries one run into the next.
"""

from hypothesis import settings

settings.register_profile("mpcshare", deadline=None, derandomize=True, database=None,
                          print_blob=True)
settings.load_profile("mpcshare")
