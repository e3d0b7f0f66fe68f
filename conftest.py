"""Test-suite settings shared by every folder (pytest reads this file before any test).

Hypothesis runs without deadlines (a busy machine must not fail a test that a quiet one
passes) and derandomised: the same examples on every run and every machine, so a failure
in CI reproduces from a fresh clone, and no example database carries one run into the next.
"""

from hypothesis import settings

settings.register_profile("mpcshare", deadline=None, derandomize=True, database=None,
                          print_blob=True)
settings.load_profile("mpcshare")


def pytest_collection_modifyitems(session, config, items):
    """Run the files that hold a test marked ``slow`` first, in their own order.

    ``make test`` runs whole files on two processes (``--dist loadfile``, with xdist's
    reordering by test count off): a file of one long test dispatched last runs on alone at
    the end. Files keep their tests' order, and the rest keep theirs.
    """
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    items.sort(key=lambda item: item.path not in slow)
