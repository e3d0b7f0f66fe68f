"""The SQLite store of a sweep: one row per trial, committed as each trial returns.

Tables
------
``trials``
    One row per trial key: ``status`` (``ok`` or ``failed``, with ``error`` and
    ``traceback``), the trial (``scenario``, ``scenario_sha256``, ``mode``, ``seed``,
    ``backend``, ``horizon``, ``params`` as JSON and one column per overridden dotted key,
    named by the key: ``"mediator.C"``), every ``summary.json`` key flattened
    (``sequencer.backend`` -> ``sequencer_backend``; ``final_pose`` as JSON and as
    ``final_pose_x``, ``final_pose_y``, ``final_pose_theta``), the provenance (``version``,
    ``git_rev``, ``git_dirty``, ``spec_hash`` of the sweep that ran it, ``trial_fn``) and the
    timing (``started``, ``finished`` in UTC ISO 8601, ``worker`` as host:pid).
``specs``
    Each spec run into the store: its hash, file, canonical JSON and trial count.
``spec_trials``
    Which trial keys each spec contains (a trial can belong to several specs: it is run once).
``claims``
    The trials a running sweep has taken (``trial_key``, ``owner`` as host:pid:token,
    ``claimed``: when it was taken or last renewed, UTC ISO 8601): two sweeps on one store
    run each trial once. A live sweep renews its claims every :data:`CLAIM_RENEW_S`; a claim
    is taken over when its process is gone (same host, seen at once) or when it has not
    been renewed for the claim timeout (a lease: a sweep on another host that died, whose
    process cannot be seen from here).

The database is in WAL mode; every write is one transaction, so a killed sweep leaves only
whole rows. Columns are added inside the write transaction after reading the table anew, so
two sweeps can add the same column. A store is checked (``PRAGMA integrity_check``) when it is
opened: a corrupt file is an error, never a store whose trials look done. ``export`` opens
it read-only. Booleans are stored as 0 / 1.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import secrets
import socket
import sqlite3
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

from mpcshare.atomic import temp_beside
from mpcshare.errors import InputError
from mpcshare.sweep.spec import Sweep, Trial, canonical_json
from mpcshare.targets import check_file

SCHEMA_VERSION = "1"

#: A claim not renewed for this long is taken over by another sweep [s] (``--claim-timeout``).
DEFAULT_CLAIM_TIMEOUT_S = 300.0
#: How often a live sweep renews its claims [s]; a claim timeout is at least 3 times this.
CLAIM_RENEW_S = 10.0
MIN_CLAIM_TIMEOUT_S = 3 * CLAIM_RENEW_S

#: Columns of a trial row before the parameters and the summary.
TRIAL_COLUMNS: tuple[tuple[str, str], ...] = (
    ("trial_key", "TEXT PRIMARY KEY"),
    ("status", "TEXT NOT NULL"),
    ("error", "TEXT"),
    ("traceback", "TEXT"),
    ("spec_hash", "TEXT NOT NULL"),
    ("trial_index", "INTEGER"),
    ("scenario", "TEXT"),
    ("scenario_sha256", "TEXT"),
    ("mode", "TEXT"),
    ("seed", "INTEGER"),
    ("backend", "TEXT"),
    ("horizon", "INTEGER"),
    ("params", "TEXT"),
    ("trial_fn", "TEXT"),
    ("version", "TEXT"),
    ("git_rev", "TEXT"),
    ("git_dirty", "INTEGER"),
    ("started", "TEXT"),
    ("finished", "TEXT"),
    ("worker", "TEXT"),
)

#: Columns of ``summary.json`` (the runner's contract), flattened, created up front so that a
#: store has them even before a trial returns; any further key gets a column when it appears.
SUMMARY_COLUMNS: tuple[tuple[str, str], ...] = (
    ("termination", "TEXT"),
    ("reached_goal", "INTEGER"),
    ("collided", "INTEGER"),
    ("fell", "INTEGER"),
    ("steps", "INTEGER"),
    ("sim_time_s", "REAL"),
    ("wall_time_s", "REAL"),
    ("min_clearance_m", "REAL"),
    ("path_length_m", "REAL"),
    ("mean_alpha", "REAL"),
    ("max_alpha", "REAL"),
    ("correction_fraction", "REAL"),
    ("alpha_total_variation", "REAL"),
    ("mean_intervention_m", "REAL"),
    ("final_pose", "TEXT"),
    ("final_pose_x", "REAL"),
    ("final_pose_y", "REAL"),
    ("final_pose_theta", "REAL"),
    ("sequencer_backend", "TEXT"),
    ("sequencer_horizon", "INTEGER"),
    ("sequencer_fallbacks", "INTEGER"),
    ("sequencer_solve_us_median", "REAL"),
    ("sequencer_solve_us_p99", "REAL"),
    ("hit", "TEXT"),
    ("fault", "TEXT"),
    ("protective_stops", "INTEGER"),
)

#: Summary keys that repeat a trial column: the trial's own value is kept.
_DUPLICATE_KEYS = frozenset({"scenario", "mode", "seed"})

#: Columns that differ between two runs of the same trial (timing and placement): a trial is
#: deterministic given its key in every other column.
TIMING_COLUMNS: frozenset[str] = frozenset({
    "started", "finished", "worker", "wall_time_s",
    "sequencer_solve_us_median", "sequencer_solve_us_p99",
})


@dataclass(frozen=True)
class Provenance:
    """Where the code that ran a sweep came from.

    Attributes
    ----------
    version : str
        ``mpcshare.__version__``.
    git_rev : str
        ``git rev-parse HEAD`` of the package's checkout, or ``"unknown"``.
    git_dirty : bool or None
        Whether tracked files differ from that revision (None if unknown).
    """

    version: str
    git_rev: str
    git_dirty: bool | None


def provenance() -> Provenance:
    """The package version and, if it runs from a git checkout, its revision."""
    from mpcshare import __version__

    pkg = Path(__file__).resolve().parents[1]
    rev, dirty = "unknown", None

    def git(*args: str) -> str | None:
        try:
            out = subprocess.run(["git", *args], cwd=pkg, capture_output=True, text=True,
                                 timeout=10, check=False)
        except (OSError, subprocess.SubprocessError):
            return None
        return out.stdout.strip() if out.returncode == 0 else None

    top = git("rev-parse", "--show-toplevel")
    # Only the checkout that holds this package, not a repository that holds a venv.
    if top and Path(top).resolve() == pkg.parent:
        rev = git("rev-parse", "HEAD") or "unknown"
        status = git("status", "--porcelain", "--untracked-files=no")
        dirty = None if status is None else bool(status)
    return Provenance(__version__, rev, dirty)


def utc_now() -> str:
    """Now in UTC, ISO 8601 with milliseconds (``2025-01-31T12:00:00.123+00:00``)."""
    return datetime.now(UTC).isoformat(timespec="milliseconds")


def flatten_summary(summary: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten a ``summary.json`` dict into column -> SQLite value.

    Nested tables join with ``_`` (``sequencer.backend`` -> ``sequencer_backend``); lists
    become JSON text; ``final_pose`` also gives ``final_pose_x``, ``_y``, ``_theta``.
    """
    out: dict[str, Any] = {}
    for k, v in summary.items():
        col = f"{prefix}{k}"
        if not prefix and k in _DUPLICATE_KEYS:
            continue
        if isinstance(v, dict):
            out.update(flatten_summary(v, col + "_"))
            continue
        v = _plain(v)
        if isinstance(v, list):
            out[col] = json.dumps(v)
            if col == "final_pose" and len(v) == 3:
                out.update(zip(("final_pose_x", "final_pose_y", "final_pose_theta"),
                               (_plain(x) for x in v), strict=True))
        else:
            out[col] = v
    return out


def _plain(v: Any) -> Any:
    """Python values for numpy scalars and arrays."""
    if hasattr(v, "tolist") and not isinstance(v, str | bytes):
        return v.tolist()
    if isinstance(v, tuple):
        return [_plain(x) for x in v]
    if isinstance(v, list):
        return [_plain(x) for x in v]
    return v


def _sql_value(v: Any) -> Any:
    v = _plain(v)
    if v is None or isinstance(v, bool | int | str):
        return v
    if isinstance(v, float):
        return None if math.isnan(v) else v
    return json.dumps(v, sort_keys=True)


def _q(name: str) -> str:
    """Quote an identifier (column names may hold dots)."""
    return '"' + name.replace('"', '""') + '"'


def _db_message(e: sqlite3.Error) -> str:
    text = str(e)
    if "not a database" in text:
        return "not a sweep store (not an SQLite file)"
    if "malformed" in text or "corrupt" in text:
        return f"the SQLite file is corrupt ({text}): restore it from a copy or start a new store"
    return text


def _owner_alive(owner: str) -> bool:
    """Whether the sweep that holds a claim (``host:pid:token``) may still be running.

    On this host, whether its process exists; a sweep on another host cannot be seen from
    here (True): its lease decides (:meth:`Store.claim`).
    """
    host, _, rest = owner.partition(":")
    pid_text = rest.partition(":")[0]
    if host != socket.gethostname() or not pid_text.isdigit():
        return True
    pid = int(pid_text)
    if pid == os.getpid():
        return False  # this process: a claim left by an earlier sweep here
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _utc_clock() -> datetime:
    return datetime.now(UTC)


def _stamp(t: datetime) -> str:
    return t.isoformat(timespec="milliseconds")


def lease_left(claimed: str | None, now: datetime, timeout_s: float) -> float:
    """Seconds until a claim renewed at ``claimed`` (ISO 8601) expires; <= 0 once expired.

    A stamp that cannot be read (not ISO 8601, no time zone) has expired: a claim that says
    nothing about when it was renewed holds nothing.
    """
    try:
        t = datetime.fromisoformat(str(claimed))
        return float(timeout_s - (now - t).total_seconds())
    except (TypeError, ValueError, OverflowError):
        return -math.inf


@dataclass(frozen=True)
class Holder:
    """Another sweep that holds trials this one waits for.

    Attributes
    ----------
    owner : str
        ``host:pid:token`` of the sweep.
    trials : int
        How many of the trials asked about it holds.
    expires_in_s : float
        Seconds until the lease of its most recently renewed claim expires, unless it
        renews it again [s].
    """

    owner: str
    trials: int
    expires_in_s: float


def claim_owner() -> str:
    """A fresh claim owner for one sweep of this process (``host:pid:token``)."""
    return f"{socket.gethostname()}:{os.getpid()}:{secrets.token_hex(4)}"


def check_csv_target(out: str | Path) -> None:
    """Refuse a CSV target that cannot be written, before any long work.

    See :func:`mpcshare.targets.check_file`.
    """
    check_file(out, "--csv")


class Store:
    """A sweep store: an SQLite file, opened in WAL mode.

    Parameters
    ----------
    path : str or Path
        The database file (created if missing, with its folder).
    create : bool
        Create the file and its tables if missing; if False, a missing file is an
        :class:`InputError`.
    clock : callable, optional
        ``clock() -> datetime`` (time zone aware): the time that stamps and ages claims;
        default: UTC now. Tests pass a clock they move by hand.

    Notes
    -----
    Only the process that runs the sweep writes; workers return results to it. Use as a
    context manager, or call :meth:`close`.
    """

    def __init__(self, path: str | Path, create: bool = True,
                 clock: Callable[[], datetime] | None = None) -> None:
        self.path = Path(path)
        self.readonly = not create
        self.clock = clock or _utc_clock
        where = str(path)
        if not create and not self.path.is_file():
            raise InputError(where, "(store)", "no such sweep store")
        if self.path.exists() and not self.path.is_file():
            raise InputError(where, "(store)", "is a directory, not an SQLite file")
        if create:
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as e:
                raise InputError(where, "(store)",
                                 f"cannot create its folder: {e.strerror}") from None
        fresh = create and not self.path.exists()
        try:
            if create:
                self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=60.0)
            else:  # export: never write into the file read
                uri = f"{self.path.resolve().as_uri()}?mode=ro"
                self.conn = sqlite3.connect(uri, uri=True, isolation_level=None, timeout=60.0)
        except sqlite3.Error as e:
            raise InputError(where, "(store)", f"cannot open: {e}") from None
        try:
            self.conn.execute("PRAGMA busy_timeout=60000")
            self._check_integrity()
            if create:
                self.conn.execute("PRAGMA journal_mode=WAL")
                self.conn.execute("PRAGMA synchronous=NORMAL")
                self._create()
            else:
                self._check_schema()
            self._columns = self._read_columns()
        except (sqlite3.DatabaseError, InputError) as e:
            self.conn.close()
            if fresh:  # a store this call created and could not set up: not left behind
                for suffix in ("", "-wal", "-shm", "-journal"):
                    with contextlib.suppress(OSError):
                        os.unlink(f"{self.path}{suffix}")
            if isinstance(e, InputError):
                raise
            raise InputError(where, "(store)", _db_message(e)) from None

    def _check_integrity(self) -> None:
        rows = self.conn.execute("PRAGMA integrity_check").fetchall()
        if [tuple(r) for r in rows] != [("ok",)]:
            first = str(rows[0][0]) if rows else "no answer"
            raise InputError(str(self.path), "(store)",
                             f"the SQLite file is corrupt ({first}): restore it from a copy "
                             "or start a new store; no trial is skipped on its word")

    def _check_schema(self) -> None:
        tables = {r[0] for r in self.conn.execute(
            "SELECT name FROM sqlite_master WHERE type = 'table'")}
        if not {"trials", "meta", "specs", "spec_trials"} <= tables:
            raise InputError(str(self.path), "(store)",
                             "not a sweep store (no trials table): written by `mpcshare sweep`?")
        row = self.conn.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
        if row is None or row[0] != SCHEMA_VERSION:
            raise InputError(str(self.path), "(store)",
                             f"store schema {row[0] if row else 'missing'}, this version reads "
                             f"{SCHEMA_VERSION}")

    # -- schema -------------------------------------------------------------------------
    def _create(self) -> None:
        with self.transaction():
            cols = ", ".join(f"{_q(n)} {t}" for n, t in (*TRIAL_COLUMNS, *SUMMARY_COLUMNS))
            self.conn.execute(f"CREATE TABLE IF NOT EXISTS trials ({cols})")
            self.conn.execute(
                "CREATE TABLE IF NOT EXISTS specs (id INTEGER PRIMARY KEY, "
                "spec_hash TEXT UNIQUE NOT NULL, source TEXT, spec_json TEXT, "
                "n_trials INTEGER, created TEXT)"
            )
            self.conn.execute(
                "CREATE TABLE IF NOT EXISTS spec_trials (spec_hash TEXT NOT NULL, "
                "trial_key TEXT NOT NULL, trial_index INTEGER, "
                "PRIMARY KEY (spec_hash, trial_key))"
            )
            self.conn.execute("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT)")
            self.conn.execute("CREATE TABLE IF NOT EXISTS claims (trial_key TEXT PRIMARY KEY, "
                              "owner TEXT NOT NULL, claimed TEXT)")
            self.conn.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (SCHEMA_VERSION,))
            self.conn.execute("CREATE INDEX IF NOT EXISTS trials_spec ON trials (spec_hash)")
        (schema,) = self.conn.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
        if schema != SCHEMA_VERSION:
            raise InputError(str(self.path), "(store)",
                             f"store schema {schema}, this version writes {SCHEMA_VERSION}")

    def _read_columns(self) -> list[str]:
        return [r[1] for r in self.conn.execute("PRAGMA table_info(trials)")]

    def _ensure_columns(self, names: Sequence[str]) -> None:
        """Add a column per new name (inside the caller's transaction).

        The columns are read anew first: another sweep on the same store may have added
        one since this store was opened (the transaction's lock keeps it from racing).
        """
        if any(name not in self._columns for name in names):
            self._columns = self._read_columns()
        known = {c.lower(): c for c in self._columns}
        for name in names:
            if name in self._columns:
                continue
            if name.lower() in known:
                raise InputError(str(self.path), name,
                                 f"column clashes with {known[name.lower()]!r} "
                                 "(SQLite column names ignore case)")
            self.conn.execute(f"ALTER TABLE trials ADD COLUMN {_q(name)}")
            self._columns.append(name)
            known[name.lower()] = name

    @property
    def columns(self) -> list[str]:
        """The columns of the ``trials`` table, in order."""
        return list(self._columns)

    @contextlib.contextmanager
    def transaction(self) -> Iterator[sqlite3.Connection]:
        """One write transaction (``BEGIN IMMEDIATE`` ... ``COMMIT``, rolled back on error).

        An SQLite failure (a full disk, a file gone corrupt) becomes an :class:`InputError`
        naming the store: the rows committed before it are kept, and a rerun resumes.
        """
        try:
            self.conn.execute("BEGIN IMMEDIATE")
            try:
                yield self.conn
            except BaseException:
                with contextlib.suppress(sqlite3.Error):
                    self.conn.execute("ROLLBACK")
                raise
            self.conn.execute("COMMIT")
        except sqlite3.DatabaseError as e:
            with contextlib.suppress(sqlite3.Error):
                if self.conn.in_transaction:
                    self.conn.execute("ROLLBACK")
            raise InputError(str(self.path), "(store)",
                             f"cannot write: {_db_message(e)}; the rows committed so far are "
                             "kept (run again to resume)") from None

    # -- claims -------------------------------------------------------------------------
    def claim(self, key: str, owner: str, since: str,
              timeout_s: float = DEFAULT_CLAIM_TIMEOUT_S) -> str:
        """Take a trial for ``owner``: ``"mine"``, ``"done"`` (a row says so) or ``"busy"``.

        ``done`` is an ``ok`` row, or a ``failed`` one finished after ``since`` (another
        sweep ran it meanwhile: it is not run twice). ``busy``: another sweep holds it, its
        process may be alive and its claim was renewed less than ``timeout_s`` [s] ago (by
        :attr:`clock`). A claim of a process gone from this host, or of any sweep whose lease
        has expired (a sweep that died on another host), is taken over.
        """
        now = self.clock()
        with self.transaction() as c:
            row = c.execute("SELECT status, finished FROM trials WHERE trial_key = ?",
                            (key,)).fetchone()
            if row is not None and (row[0] == "ok" or (row[1] or "") > since):
                return "done"
            held = c.execute("SELECT owner, claimed FROM claims WHERE trial_key = ?",
                             (key,)).fetchone()
            if held is not None and held[0] != owner and _owner_alive(held[0]) \
                    and lease_left(held[1], now, timeout_s) > 0.0:
                return "busy"
            c.execute("INSERT OR REPLACE INTO claims VALUES (?, ?, ?)", (key, owner, _stamp(now)))
        return "mine"

    def renew(self, owner: str) -> int:
        """Stamp every claim of ``owner`` with :attr:`clock`'s now; returns how many."""
        with self.transaction() as c:
            cur = c.execute("UPDATE claims SET claimed = ? WHERE owner = ?",
                            (_stamp(self.clock()), owner))
            return int(cur.rowcount)

    def holders(self, keys: Sequence[str],
                timeout_s: float = DEFAULT_CLAIM_TIMEOUT_S) -> list[Holder]:
        """Who holds these trials' claims, by owner, in order of expiry (for a waiting sweep)."""
        now = self.clock()
        rows = self.conn.execute("SELECT trial_key, owner, claimed FROM claims").fetchall()
        wanted = set(keys)
        by: dict[str, list[float]] = {}
        for key, owner, claimed in rows:
            if key in wanted:
                by.setdefault(owner, []).append(lease_left(claimed, now, timeout_s))
        out = [Holder(o, len(left), max(left)) for o, left in by.items()]
        return sorted(out, key=lambda h: (h.expires_in_s, h.owner))

    @contextlib.contextmanager
    def renewing(self, owner: str, every_s: float = CLAIM_RENEW_S) -> Iterator[None]:
        """Renew ``owner``'s claims every ``every_s`` [s] in a thread while the block runs.

        The thread has its own connection (an SQLite connection belongs to the thread that
        opened it); a renewal that fails (the store locked for long, the disk gone) is
        tried again at the next period: the sweep's own writes report such a store.
        """
        stop = threading.Event()

        def loop() -> None:
            try:
                conn = sqlite3.connect(self.path, isolation_level=None, timeout=60.0)
            except sqlite3.Error:
                return
            try:
                while not stop.wait(every_s):
                    with contextlib.suppress(sqlite3.Error):
                        conn.execute("UPDATE claims SET claimed = ? WHERE owner = ?",
                                     (_stamp(self.clock()), owner))
            finally:
                conn.close()

        th = threading.Thread(target=loop, name="sweep-claims", daemon=True)
        th.start()
        try:
            yield
        finally:
            stop.set()
            th.join(timeout=60.0)

    def release(self, owner: str, keys: Sequence[str] | None = None) -> None:
        """Drop ``owner``'s claims (all, or on these keys)."""
        with self.transaction() as c:
            if keys is None:
                c.execute("DELETE FROM claims WHERE owner = ?", (owner,))
            else:
                c.executemany("DELETE FROM claims WHERE owner = ? AND trial_key = ?",
                              [(owner, k) for k in keys])

    # -- writing ------------------------------------------------------------------------
    def add_spec(self, sweep: Sweep, trials: Sequence[Trial]) -> None:
        """Register a spec, its trial keys and one column per overridden key."""
        fixed = {n for n, _ in (*TRIAL_COLUMNS, *SUMMARY_COLUMNS)}
        for key in (*sweep.param_keys, *sweep.variables):
            if key in fixed:
                where = f"random.{key}" if key in sweep.variables else key
                raise InputError(sweep.source, where, "a parameter column would shadow a "
                                 "trial column of the same name")
        with self.transaction() as c:
            self._ensure_columns([*sweep.param_keys, *sweep.variables])
            c.execute(
                "INSERT OR IGNORE INTO specs (spec_hash, source, spec_json, n_trials, created) "
                "VALUES (?, ?, ?, ?, ?)",
                (sweep.spec_hash, sweep.source, canonical_json(sweep.canonical()), len(trials),
                 utc_now()),
            )
            c.executemany(
                "INSERT OR IGNORE INTO spec_trials VALUES (?, ?, ?)",
                [(sweep.spec_hash, t.key, t.index) for t in trials],
            )

    def finished_keys(self, keys: Sequence[str] | None = None) -> set[str]:
        """Keys of the trials whose row says ``ok`` (failed trials are run again)."""
        rows = self.conn.execute("SELECT trial_key FROM trials WHERE status = 'ok'")
        done = {r[0] for r in rows}
        return done if keys is None else done & set(keys)

    def record(
        self,
        trial: Trial,
        sweep: Sweep,
        prov: Provenance,
        *,
        summary: dict[str, Any] | None,
        error: str | None = None,
        traceback: str | None = None,
        started: str | None = None,
        finished: str | None = None,
        worker: str | None = None,
    ) -> None:
        """Write one trial's row (replacing an earlier failed one) in one transaction."""
        row: dict[str, Any] = {
            "trial_key": trial.key,
            "status": "ok" if summary is not None and error is None else "failed",
            "error": error,
            "traceback": traceback,
            "spec_hash": sweep.spec_hash,
            "trial_index": trial.index,
            "scenario": sweep.scenario,
            "scenario_sha256": sweep.scenario_sha256,
            "mode": trial.mode,
            "seed": trial.seed,
            "backend": trial.backend,
            "horizon": trial.horizon,
            "params": canonical_json(trial.params),
            "trial_fn": sweep.trial,
            "version": prov.version,
            "git_rev": prov.git_rev,
            "git_dirty": prov.git_dirty,
            "started": started,
            "finished": finished,
            "worker": worker,
        }
        row.update(trial.params)
        row.update(trial.draws)  # the draw variables, a column each
        if summary is not None:
            row.update(flatten_summary(summary))
        names = list(row)
        with self.transaction() as c:
            self._ensure_columns(names)
            cols = ", ".join(_q(n) for n in names)
            marks = ", ".join("?" for _ in names)
            c.execute(f"INSERT OR REPLACE INTO trials ({cols}) VALUES ({marks})",
                      [_sql_value(row[n]) for n in names])
            if not self.readonly:
                c.execute("DELETE FROM claims WHERE trial_key = ?", (trial.key,))

    # -- reading ------------------------------------------------------------------------
    def rows(self, spec_hash: str | None = None) -> Iterator[dict[str, Any]]:
        """Trial rows as dicts: all, or those of one spec, in spec then trial order."""
        cols = ", ".join(f"t.{_q(c)}" for c in self._columns)
        if spec_hash is None:
            sql = (f"SELECT {cols} FROM trials t LEFT JOIN specs s ON s.spec_hash = t.spec_hash "
                   "ORDER BY s.id, t.trial_index, t.trial_key")
            cur = self.conn.execute(sql)
        else:
            sql = (f"SELECT {cols} FROM spec_trials m JOIN trials t ON t.trial_key = m.trial_key "
                   "WHERE m.spec_hash = ? ORDER BY m.trial_index")
            cur = self.conn.execute(sql, (spec_hash,))
        for r in cur:
            yield dict(zip(self._columns, r, strict=True))

    def count(self, status: str | None = None) -> int:
        """Number of trial rows (of one status, if given)."""
        if status is None:
            return int(self.conn.execute("SELECT count(*) FROM trials").fetchone()[0])
        sql = "SELECT count(*) FROM trials WHERE status = ?"
        return int(self.conn.execute(sql, (status,)).fetchone()[0])

    def export_csv(self, out: str | Path | None, spec_hash: str | None = None) -> int:
        """Write the trial rows as CSV (header = columns); returns the number of rows.

        Parameters
        ----------
        out : str or Path or None
            The CSV file, written to a temporary file beside it and renamed into place;
            None writes to stdout.
        spec_hash : str, optional
            Only the trials of this spec.
        """
        self._columns = self._read_columns()  # another sweep may have added some
        if out is None:
            return self._write_csv(sys.stdout, spec_hash)
        dest = Path(out)
        check_csv_target(out)
        try:
            dest.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = temp_beside(dest, suffix=".tmp")
        except OSError as e:
            raise InputError(str(out), "--csv", f"cannot write: {e.strerror}") from None
        try:
            with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
                n = self._write_csv(f, spec_hash)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, dest)
        except OSError as e:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise InputError(str(out), "--csv", f"cannot write: {e.strerror}") from None
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
        return n

    def _write_csv(self, f: TextIO, spec_hash: str | None) -> int:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(self._columns)
        n = 0
        for row in self.rows(spec_hash):
            w.writerow(["" if v is None else v for v in row.values()])
            n += 1
        return n

    def close(self) -> None:
        """Close the connection."""
        self.conn.close()

    def __enter__(self) -> Store:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
