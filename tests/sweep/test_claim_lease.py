"""Sweeps across hosts: a claim is a lease, and a sweep that waits on another says so.

Every time here is a clock the test moves by hand (:class:`Clock`, passed to the store), and
the sweep's polling sleep moves it too: nothing depends on how fast the machine is.
"""

from __future__ import annotations

import threading
from datetime import UTC, datetime, timedelta

import pytest

from mpcshare.cli.sweep import claim_timeout
from mpcshare.errors import InputError
from mpcshare.sweep import Store, load_spec, run_sweep
from mpcshare.sweep import executor as executor_module
from mpcshare.sweep.store import lease_left, provenance
from mpcshare.sweep.testing import fake_trial

#: A sweep on another host: its process cannot be seen from here, only its lease.
ELSEWHERE = "chair-lab-2:4242:beef"
LEASE = 60.0


class Clock:
    """A clock that moves only when told (time zone aware, as the store's)."""

    def __init__(self) -> None:
        self.now = datetime(2026, 1, 1, 12, 0, tzinfo=UTC)

    def __call__(self) -> datetime:
        return self.now

    def advance(self, s: float) -> None:
        self.now += timedelta(seconds=s)


@pytest.fixture
def spec(tmp_path):
    p = tmp_path / "spec.toml"
    p.write_text('scenario = "paper-doorway"\nmodes = ["human"]\nseeds = 3\n'
                 'trial = "mpcshare.sweep.testing:fake_trial"\n')
    return load_spec(p)


def _held_elsewhere(db, spec, clock: Clock, keys: list[str]) -> None:
    """Claims of a sweep on another host, stamped at the clock's now."""
    with Store(db, clock=clock) as other:
        other.add_spec(spec, spec.trials())
        for k in keys:
            assert other.claim(k, ELSEWHERE, "") == "mine"


def test_a_claim_from_another_host_is_busy_until_its_lease_expires_then_taken_over(
        tmp_path, spec):
    """(Break: treat another host's claim as alive forever, as before: 'busy' at +61 s.)"""
    clock = Clock()
    key = spec.trials()[0].key
    _held_elsewhere(tmp_path / "s.sqlite", spec, clock, [key])
    with Store(tmp_path / "s.sqlite", clock=clock) as store:
        clock.advance(LEASE - 1.0)
        assert store.claim(key, "here:1:a", "", LEASE) == "busy"
        (h,) = store.holders([key], LEASE)
        assert (h.owner, h.trials, h.expires_in_s) == (ELSEWHERE, 1, pytest.approx(1.0))
        clock.advance(2.0)
        assert store.claim(key, "here:1:a", "", LEASE) == "mine"
        assert store.holders([key], LEASE)[0].owner == "here:1:a"


def test_a_renewed_claim_stays_held_past_the_first_lease(tmp_path, spec):
    """A live sweep's renewal restarts its lease. (Break: renew() a no-op: 'mine' at +90 s.)"""
    clock = Clock()
    key = spec.trials()[0].key
    db = tmp_path / "s.sqlite"
    _held_elsewhere(db, spec, clock, [key])
    with Store(db, clock=clock) as holder, Store(db, clock=clock) as waiter:
        clock.advance(50.0)
        assert holder.renew(ELSEWHERE) == 1
        clock.advance(40.0)  # 90 s after the claim, 40 s after the renewal
        assert waiter.claim(key, "here:1:a", "", LEASE) == "busy"
        assert waiter.holders([key], LEASE)[0].expires_in_s == pytest.approx(20.0)
        clock.advance(21.0)
        assert waiter.claim(key, "here:1:a", "", LEASE) == "mine"


def test_the_renewing_thread_restamps_the_claims_while_the_sweep_runs(tmp_path, spec):
    """The thread renews with the store's clock: its stamp is the moved clock's."""
    clock = Clock()
    key = spec.trials()[0].key
    db = tmp_path / "s.sqlite"
    _held_elsewhere(db, spec, clock, [key])
    clock.advance(1000.0)
    with Store(db, clock=clock) as store:
        seen = threading.Event()
        with store.renewing(ELSEWHERE, every_s=0.01):
            for _ in range(6000):  # up to 60 s (10x a quiet machine's need, and more)
                (h,) = store.holders([key], LEASE)
                if h.expires_in_s == pytest.approx(LEASE):
                    seen.set()
                    break
                seen.wait(0.01)
        assert seen.is_set(), "the claim was never renewed"


def test_a_sweep_waiting_on_a_live_one_says_who_and_when_the_lease_expires(
        tmp_path, spec, monkeypatch):
    """One line when the wait starts (the holder, the lease left), none while it goes on,
    then the trial is taken over once the lease has run out and all three are run here.
    (Break: drop the notice: no line; or ignore the lease: the sweep waits for ever.)"""
    clock = Clock()
    db = tmp_path / "s.sqlite"
    held = spec.trials()[1].key
    _held_elsewhere(db, spec, clock, [held])
    polls = []

    def poll() -> None:  # the sweep's poll: 10 s of the clock each
        polls.append(clock.now)
        assert len(polls) < 100, "still waiting long after the lease expired"
        clock.advance(10.0)

    monkeypatch.setattr(executor_module, "_poll", poll)
    lines: list[str] = []
    with Store(db, clock=clock) as store:
        rep = run_sweep(spec, store, trial_fn=fake_trial, claim_timeout_s=LEASE,
                        notify=lines.append)
    assert rep.run == 3 and rep.not_run == 0 and rep.elsewhere == 0
    assert len(polls) == 6  # +10 s .. +60 s: still held; taken over after the sixth poll
    assert len(lines) == 1, lines
    assert ELSEWHERE in lines[0] and "1 trial " in lines[0]
    assert "expires in 60 s" in lines[0]


def test_a_claim_of_a_finished_sweep_is_not_waited_for(tmp_path, spec, monkeypatch):
    """A trial the other sweep finished meanwhile is counted as run elsewhere, not rerun."""
    clock = Clock()
    db = tmp_path / "s.sqlite"
    held = spec.trials()[0]
    _held_elsewhere(db, spec, clock, [held.key])

    def poll() -> None:  # the other sweep records its trial during our wait
        with Store(db, clock=clock) as other:
            other.record(held, spec, provenance(), summary=fake_trial(held.run_spec()),
                         finished="9999-12-31T00:00:00.000+00:00")

    monkeypatch.setattr(executor_module, "_poll", poll)
    with Store(db, clock=clock) as store:
        rep = run_sweep(spec, store, trial_fn=fake_trial, claim_timeout_s=LEASE,
                        notify=lambda line: None)
    assert (rep.run, rep.elsewhere) == (2, 1)


def test_an_unreadable_claim_stamp_has_expired():
    now = datetime(2026, 1, 1, tzinfo=UTC)
    assert lease_left("then", now, LEASE) < 0
    assert lease_left(None, now, LEASE) < 0
    assert lease_left(now.isoformat(), now, LEASE) == LEASE


@pytest.mark.parametrize("text, seconds", [(None, 300.0), ("90", 90.0), ("90s", 90.0),
                                           ("10min", 600.0), ("1h", 3600.0), (" 2 h", 7200.0)])
def test_claim_timeout_reads_seconds_and_units(text, seconds):
    assert claim_timeout(text) == seconds


@pytest.mark.parametrize("text", ["", "nan", "inf", "-60", "5", "29.9s", "8d", "1e9", "10 mins",
                                  "x"])
def test_claim_timeout_refuses_what_is_no_lease(text):
    with pytest.raises(InputError, match="--claim-timeout"):
        claim_timeout(text)
