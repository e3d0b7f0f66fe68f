"""Which code ran a study's rows (:func:`mpcshare.sweep.study.revisions_text`)."""

from mpcshare.sweep.study import revisions_text


def test_rows_are_counted_per_series_and_revision_and_a_dirty_checkout_is_marked():
    """Hand-made rows: two series, three revisions, one run from a dirty checkout.

    Fails if the dirty flag is dropped (the ``+dirty`` rows merge with the clean ones), if
    the revision is not shortened to 7 digits, or if series are merged.
    """
    rows = [{"s": "paper", "git_rev": "a" * 40, "git_dirty": 0},
            {"s": "paper", "git_rev": "a" * 40, "git_dirty": 0},
            {"s": "paper", "git_rev": "a" * 40, "git_dirty": 1},
            {"s": "human", "git_rev": "b" * 40, "git_dirty": None},
            {"s": "paper", "git_rev": None}]
    assert revisions_text(rows, lambda r: r["s"]) == (
        "`paper` 2 at aaaaaaa, 1 at aaaaaaa+dirty, 1 at unknown; `human` 1 at bbbbbbb")
