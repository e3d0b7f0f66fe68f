from hypothesis import settings


def test_the_suite_runs_hypothesis_without_deadlines_and_derandomised():
    # conftest.py at the top of the tree loads the profile before any test: a busy machine
    # must not fail what a quiet one passes, and CI's examples are the developer's.
    assert settings.default.deadline is None
    assert settings.default.derandomize
    assert settings.default.database is None
