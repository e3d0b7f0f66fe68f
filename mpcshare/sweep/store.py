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

The database is in WAL mode; every write is one transaction, so a killed sweep leaves only
whole rows. Booleans are stored as 0 / 1.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import os
import sqlite3
import subprocess
import sys
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, TextIO

from mpcshare.errors import InputError
from mpcshare.sweep.spec import Sweep, Trial, canonical_json

SCHEMA_VERSION = "1"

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


class Store:
    """A sweep store: an SQLite file, opened in WAL mode.

    Parameters
    ----------
    path : str or Path
        The database file (created if missing, with its folder).
    create : bool
        Create the file and its tables if missing; if False, a missing file is an
        :class:`InputError`.

    Notes
    -----
    Only the process that runs the sweep writes; workers return results to it. Use as a
    context manager, or call :meth:`close`.
    """

    def __init__(self, path: str | Path, create: bool = True) -> None:
        self.path = Path(path)
        if not create and not self.path.is_file():
            raise InputError(str(path), "(store)", "no such sweep store")
        if create:
            if self.path.exists() and not self.path.is_file():
                raise InputError(str(path), "(store)", "is a directory, not an SQLite file")
            self.path.parent.mkdir(parents=True, exist_ok=True)
        try:
            self.conn = sqlite3.connect(self.path, isolation_level=None, timeout=60.0)
            self.conn.execute("PRAGMA journal_mode=WAL")
            self.conn.execute("PRAGMA synchronous=NORMAL")
            self.conn.execute("PRAGMA busy_timeout=60000")
            self._create()
        except sqlite3.DatabaseError as e:
            raise InputError(str(path), "(store)", f"not a sweep store: {e}") from None
        self._columns = self._read_columns()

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
            self.conn.execute("INSERT OR IGNORE INTO meta VALUES ('schema', ?)", (SCHEMA_VERSION,))
            self.conn.execute("CREATE INDEX IF NOT EXISTS trials_spec ON trials (spec_hash)")
        (schema,) = self.conn.execute("SELECT value FROM meta WHERE key = 'schema'").fetchone()
        if schema != SCHEMA_VERSION:
            raise InputError(str(self.path), "(store)",
                             f"store schema {schema}, this version writes {SCHEMA_VERSION}")

    def _read_columns(self) -> list[str]:
        return [r[1] for r in self.conn.execute("PRAGMA table_info(trials)")]

    def _ensure_columns(self, names: Sequence[str]) -> None:
        """Add a column per new name (inside the caller's transaction)."""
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
        """One write transaction (``BEGIN IMMEDIATE`` ... ``COMMIT``, rolled back on error)."""
        self.conn.execute("BEGIN IMMEDIATE")
        try:
            yield self.conn
        except BaseException:
            self.conn.execute("ROLLBACK")
            raise
        self.conn.execute("COMMIT")

    # -- writing ------------------------------------------------------------------------
    def add_spec(self, sweep: Sweep, trials: Sequence[Trial]) -> None:
        """Register a spec, its trial keys and one column per overridden key."""
        fixed = {n for n, _ in (*TRIAL_COLUMNS, *SUMMARY_COLUMNS)}
        for key in sweep.param_keys:
            if key in fixed:
                raise InputError(sweep.source, key, "a parameter column would shadow a "
                                 "trial column of the same name")
        with self.transaction() as c:
            self._ensure_columns(sweep.param_keys)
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
        if summary is not None:
            row.update(flatten_summary(summary))
        names = list(row)
        with self.transaction() as c:
            self._ensure_columns(names)
            cols = ", ".join(_q(n) for n in names)
            marks = ", ".join("?" for _ in names)
            c.execute(f"INSERT OR REPLACE INTO trials ({cols}) VALUES ({marks})",
                      [_sql_value(row[n]) for n in names])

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
        if out is None:
            return self._write_csv(sys.stdout, spec_hash)
        dest = Path(out)
        if dest.is_dir():
            raise InputError(str(out), "--csv", "is a directory")
        try:
            dest.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent)
        except OSError as e:
            raise InputError(str(out), "--csv", f"cannot write: {e.strerror}") from None
        try:
            with os.fdopen(fd, "w", newline="", encoding="utf-8") as f:
                n = self._write_csv(f, spec_hash)
            os.replace(tmp, dest)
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
