"""The run store: one SQLite file per batch that results stream into and resume from.

A batch (22 variants x 100 runs, or a cluster job of thousands) must survive being killed: the
simulator hands over finished runs in chunks, each chunk is one SQLite transaction, so after a
crash the file holds only whole runs and :meth:`RunStore.missing_runs` says exactly what to do
next. Nothing is pickled: configs, metrics and episode records are canonical JSON text, so the
file can be read by anyone with ``sqlite3`` and can never execute code when opened.

Schema (``PRAGMA user_version`` = :data:`SCHEMA_VERSION`, ``PRAGMA application_id`` marks the file
as ours so a foreign database is refused rather than written into):

- ``batch(key, value)``: ``command``, ``config`` (JSON), ``config_hash``, ``version``, ``created``.
- ``variant(name, plan_fingerprint, config, config_hash)``: one row per design variant.
- ``run(variant, run_index, seed, metrics, record, config_hash, version, created)``, primary key
  ``(variant, run_index)``: one row per simulated episode; ``record`` is the full episode record;
  ``seed`` is the run's own key (an unsigned 64-bit number, kept in SQLite's signed INTEGER by
  its bits: values from 2^63 read back negative in raw SQL, and correctly through this class).
- ``trajectory(variant, run_index, frame_dt, frames, occupants, xy, state)``, one row per run whose
  occupants were recorded (``--trajectories``), written in the same transaction as its run:
  ``xy`` is float32 ``(frames, occupants, 2)`` and ``state`` int8 ``(frames, occupants)``
  (:data:`asi_design.sim.records.OCCUPANT_STATES`), little-endian, each zlib-compressed
  (:mod:`asi_design.runs._trajectory_blobs`): a
  100-occupant, 300 s run of the reference office at 2 frames a second is 0.54 MB of arrays and
  about 22 KB stored (most people stand still once out). A store made before this table
  gets it when next opened for writing; readers see no trajectories in one without it.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import functools
import json
import os
import sqlite3
from collections.abc import Iterable, Mapping
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from asi_design.core.canonical import canonical_json, config_hash
from asi_design.core.errors import StoreError
from asi_design.core.files import atomic_output
from asi_design.core.version import __version__
from asi_design.runs._trajectory_blobs import decode_trajectory, encode_trajectory
from asi_design.sim.records import OccupantTrajectory

__all__ = ["APPLICATION_ID", "SCHEMA_VERSION", "BatchInfo", "RunStore"]

SCHEMA_VERSION = 1
APPLICATION_ID = 0x41534944  # "ASID"
_SQLITE_MAGIC = b"SQLite format 3\x00"
_UINT64 = (0, 2**64 - 1)


def _to_sql(key: int) -> int:
    return key - 2**64 if key >= 2**63 else key


def _from_sql(value: int) -> int:
    return value + 2**64 if value < 0 else value


_SCHEMA = """
CREATE TABLE batch (key TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE variant (
    name TEXT PRIMARY KEY NOT NULL,
    plan_fingerprint TEXT,
    config TEXT NOT NULL,
    config_hash TEXT NOT NULL
);
CREATE TABLE run (
    variant TEXT NOT NULL REFERENCES variant(name),
    run_index INTEGER NOT NULL CHECK (run_index >= 0),
    seed INTEGER NOT NULL,
    metrics TEXT NOT NULL,
    record TEXT NOT NULL,
    config_hash TEXT NOT NULL,
    version TEXT NOT NULL,
    created TEXT NOT NULL,
    PRIMARY KEY (variant, run_index)
) WITHOUT ROWID;
"""
_TRAJECTORY_TABLE = """
CREATE TABLE IF NOT EXISTS trajectory (
    variant TEXT NOT NULL,
    run_index INTEGER NOT NULL,
    frame_dt REAL NOT NULL,
    frames INTEGER NOT NULL,
    occupants INTEGER NOT NULL,
    xy BLOB NOT NULL,
    state BLOB NOT NULL,
    PRIMARY KEY (variant, run_index),
    FOREIGN KEY (variant, run_index) REFERENCES run(variant, run_index)
) WITHOUT ROWID
"""


def _now() -> str:
    return datetime.now(UTC).isoformat(timespec="seconds")


@dataclasses.dataclass(frozen=True, kw_only=True)
class BatchInfo:
    """What :meth:`RunStore.open_batch` found: ``resumed`` is true when runs may already exist."""

    config_hash: str
    command: str
    version: str
    created: str
    resumed: bool


def _guard(method):
    """Turn any SQLite failure inside a public method into a one-line :class:`StoreError`."""

    @functools.wraps(method)
    def wrapper(self, *args, **kwargs):
        if self._db is None:
            raise StoreError(f"{self.path}: run store is closed")
        try:
            return method(self, *args, **kwargs)
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: {exc}") from exc

    return wrapper


class RunStore:
    """A batch's results in a real SQLite file (WAL mode, one transaction per chunk of runs).

    Args:
        path: the store file; created when missing unless ``create`` is false.
        create: allow creating a new file (readers such as ``report`` pass ``False``).
        chunk_size: runs per transaction in :meth:`add_runs`; bigger is faster, smaller loses
            less work when killed.

    Raises:
        StoreError: the file is not SQLite, not an asi-design store, from a newer schema,
            a directory, or (with ``create=False``) missing. The message names the file.
    """

    def __init__(self, path: str | os.PathLike, *, create: bool = True, chunk_size: int = 256):
        self.path = Path(path)
        if chunk_size < 1:
            raise StoreError(f"{self.path}: chunk_size must be >= 1, got {chunk_size}")
        self.chunk_size = int(chunk_size)
        self._check_file(create)
        try:
            self._db = sqlite3.connect(os.fspath(self.path), isolation_level=None, timeout=30.0)
        except sqlite3.Error as exc:
            raise StoreError(f"{self.path}: cannot open run store: {exc}") from exc
        try:
            self._setup(create)
        except sqlite3.DatabaseError as exc:
            self._db.close()
            raise StoreError(f"{self.path}: not a readable SQLite run store ({exc})") from exc
        except StoreError:
            self._db.close()
            raise

    def _check_file(self, create: bool) -> None:
        p = self.path
        if p.is_dir():
            raise StoreError(f"{p}: is a directory, not a run store")
        if not p.exists():
            if not create:
                raise StoreError(f"{p}: run store not found")
            if not p.parent.is_dir():
                raise StoreError(f"{p}: folder {p.parent} does not exist")
            return
        if p.stat().st_size == 0:
            return  # an empty file is an empty SQLite database
        with open(p, "rb") as fh:
            head = fh.read(len(_SQLITE_MAGIC))
        if head != _SQLITE_MAGIC:
            raise StoreError(f"{p}: not an SQLite database (not an asi-design run store)")

    def _setup(self, create: bool) -> None:
        db = self._db
        db.execute("PRAGMA busy_timeout = 30000")
        # Inspect before changing anything, so a foreign database is refused untouched.
        if self._is_blank():
            if not create:
                raise StoreError(f"{self.path}: empty file, not a run store (yet)")
            db.execute("PRAGMA journal_mode = WAL")
            db.execute("BEGIN IMMEDIATE")
            try:
                if self._is_blank():  # another process may have created it meanwhile
                    for statement in _SCHEMA.split(";"):
                        if statement.strip():
                            db.execute(statement)
                    db.execute(f"PRAGMA application_id = {APPLICATION_ID}")
                    db.execute(f"PRAGMA user_version = {SCHEMA_VERSION}")
                db.execute("COMMIT")
            except BaseException:
                db.execute("ROLLBACK")
                raise
        app_id = db.execute("PRAGMA application_id").fetchone()[0]
        version = db.execute("PRAGMA user_version").fetchone()[0]
        if app_id != APPLICATION_ID:
            tables = [r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type = 'table'")]
            raise StoreError(
                f"{self.path}: an SQLite database but not an asi-design run store "
                f"(tables: {', '.join(tables) or 'none'})"
            )
        if version > SCHEMA_VERSION:
            raise StoreError(
                f"{self.path}: run store schema {version} is newer than this asi-design "
                f"reads ({SCHEMA_VERSION}); upgrade asi-design"
            )
        if version < 1:
            raise StoreError(f"{self.path}: run store has no schema version; recreate it")
        # WAL lets a report read while a batch writes; NORMAL sync is still crash-safe for the
        # process (a SIGKILL loses at most the transaction in flight); only a power cut could
        # cost the last commits.
        db.execute("PRAGMA journal_mode = WAL")
        db.execute("PRAGMA synchronous = NORMAL")
        db.execute("PRAGMA foreign_keys = ON")
        try:  # additive: a store from before the occupants' trajectories gets their table
            db.execute(_TRAJECTORY_TABLE)
        except sqlite3.OperationalError:  # a read-only file: it simply has no trajectories
            pass

    def _is_blank(self) -> bool:
        db = self._db
        return (
            db.execute("PRAGMA application_id").fetchone()[0] == 0
            and db.execute("PRAGMA user_version").fetchone()[0] == 0
            and db.execute("SELECT COUNT(*) FROM sqlite_master").fetchone()[0] == 0
        )

    @contextlib.contextmanager
    def _transaction(self):
        """``BEGIN IMMEDIATE`` ... ``COMMIT``, or ``ROLLBACK`` on any exception: all or nothing.

        IMMEDIATE takes the write lock up front, so two writers queue on ``busy_timeout``
        instead of failing halfway through a chunk.
        """
        db = self._db
        db.execute("BEGIN IMMEDIATE")
        try:
            yield db
        except BaseException:
            db.execute("ROLLBACK")
            raise
        db.execute("COMMIT")

    # -- lifecycle ---------------------------------------------------------------------------

    def close(self) -> None:
        """Close the connection (a checkpoint folds the WAL back into the main file)."""
        if self._db is not None:
            self._db.close()
            self._db = None  # type: ignore[assignment]  # closed: every later use fails loudly

    def __enter__(self) -> RunStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"RunStore({str(self.path)!r})"

    # -- batch and variants ------------------------------------------------------------------

    @_guard
    def batch(self) -> dict[str, Any] | None:
        """The batch's key/value row set, ``config`` decoded; ``None`` before :meth:`open_batch`."""
        rows = dict(self._db.execute("SELECT key, value FROM batch"))
        if not rows:
            return None
        rows["config"] = json.loads(rows["config"])
        return rows

    @_guard
    def open_batch(self, config: Mapping[str, Any], *, command: str = "", restart: bool = False) -> BatchInfo:
        """Claim this store for ``config``, or resume it when it was made for the same config.

        Resuming a store made for another configuration would mix incomparable runs in one
        table, so it is refused unless ``restart`` is given, which deletes everything first.

        Raises:
            StoreError: the store belongs to a different config hash (one line, naming the file).
        """
        try:
            text, digest = canonical_json(config), config_hash(config)
        except TypeError as exc:
            raise StoreError(f"{self.path}: batch config is not JSON-serialisable: {exc}") from exc
        with self._transaction() as db:
            existing = dict(db.execute("SELECT key, value FROM batch"))
            if existing and existing.get("config_hash") != digest and not restart:
                raise StoreError(
                    f"{self.path}: made for a different configuration (config hash "
                    f"{existing.get('config_hash', '?')[:12]}, this one {digest[:12]}); use a new "
                    f"file or start over (--restart)"
                )
            if existing and existing.get("config_hash") == digest and not restart:
                return BatchInfo(
                    config_hash=digest,
                    command=existing.get("command", ""),
                    version=existing.get("version", ""),
                    created=existing.get("created", ""),
                    resumed=True,
                )
            if self._has_trajectories(db):
                db.execute("DELETE FROM trajectory")
            db.execute("DELETE FROM run")
            db.execute("DELETE FROM variant")
            db.execute("DELETE FROM batch")
            created = _now()
            db.executemany(
                "INSERT INTO batch (key, value) VALUES (?, ?)",
                [
                    ("command", command),
                    ("config", text),
                    ("config_hash", digest),
                    ("version", __version__),
                    ("created", created),
                ],
            )
        return BatchInfo(config_hash=digest, command=command, version=__version__, created=created, resumed=False)

    @_guard
    def add_variant(self, name: str, *, config: Mapping[str, Any], plan_fingerprint: str | None = None) -> str:
        """Register a design variant (idempotent); returns its config hash, stamped on its runs.

        Raises:
            StoreError: no batch opened yet, or ``name`` already registered with another config
                or plan fingerprint (its existing runs would no longer describe it).
        """
        if not isinstance(name, str) or not name:
            raise StoreError(f"{self.path}: variant name must be a non-empty string, got {name!r}")
        try:
            text, digest = canonical_json(config), config_hash(config)
        except TypeError as exc:
            raise StoreError(f"{self.path}: variant {name!r}: config is not JSON-serialisable: {exc}") from exc
        with self._transaction() as db:
            if db.execute("SELECT 1 FROM batch WHERE key = 'config_hash'").fetchone() is None:
                raise StoreError(f"{self.path}: open_batch() must be called before adding variants")
            row = db.execute("SELECT config_hash, plan_fingerprint FROM variant WHERE name = ?", (name,)).fetchone()
            if row is None:
                db.execute(
                    "INSERT INTO variant (name, plan_fingerprint, config, config_hash) VALUES (?, ?, ?, ?)",
                    (name, plan_fingerprint, text, digest),
                )
            elif row != (digest, plan_fingerprint):
                raise StoreError(
                    f"{self.path}: variant {name!r} is already stored with a different config or plan fingerprint"
                )
        return digest

    @_guard
    def variants(self) -> list[dict[str, Any]]:
        """Variants in the order they were added (the order a study file lists them)."""
        cur = self._db.execute("SELECT name, plan_fingerprint, config, config_hash FROM variant ORDER BY rowid")
        return [{"name": n, "plan_fingerprint": fp, "config": json.loads(c), "config_hash": h} for n, fp, c, h in cur]

    # -- runs --------------------------------------------------------------------------------

    @_guard
    def done_runs(self, variant: str) -> set[int]:
        """Run indices already stored for ``variant`` (empty for an unknown variant)."""
        return {r[0] for r in self._db.execute("SELECT run_index FROM run WHERE variant = ?", (variant,))}

    def missing_runs(self, variant: str, n_runs: int, *, trajectories: int = 0) -> list[int]:
        """Indices in ``range(n_runs)`` still to simulate, ascending: what a resumed batch runs.

        With ``trajectories``, runs below that index stored without their occupants'
        trajectory are missing too: simulated again (the same run, so its row is unchanged),
        they add the trajectory.
        """
        done = self.done_runs(variant)
        have = self.trajectory_runs(variant) if trajectories > 0 else set()
        return [i for i in range(int(n_runs)) if i not in done or (i < trajectories and i not in have)]

    def _encode_row(self, variant: str, row: Mapping[str, Any]) -> tuple[int, int, str, str]:
        if not isinstance(row, Mapping):
            raise StoreError(f"{self.path}: variant {variant!r}: a run must be a mapping, got {type(row).__name__}")
        idx, seed = row.get("run_index"), row.get("seed")
        for key, value in (("run_index", idx), ("seed", seed)):
            if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
                raise StoreError(
                    f"{self.path}: variant {variant!r}: run {idx!r}: {key} must be an integer, got {value!r}"
                )
        idx, seed = int(idx), int(seed)  # type: ignore[arg-type]  # both checked just above
        if idx < 0:
            raise StoreError(f"{self.path}: variant {variant!r}: run_index must be >= 0, got {idx}")
        if not _UINT64[0] <= seed <= _UINT64[1]:
            raise StoreError(
                f"{self.path}: variant {variant!r}: run {idx}: seed {seed} does not fit 64 bits (0 .. 2^64 - 1)"
            )
        seed = _to_sql(seed)
        metrics = row.get("metrics")
        if not isinstance(metrics, Mapping):
            raise StoreError(f"{self.path}: variant {variant!r}: run {idx}: metrics must be a mapping")
        try:
            return idx, seed, canonical_json(metrics), canonical_json(row.get("record", {}))
        except TypeError as exc:
            raise StoreError(f"{self.path}: variant {variant!r}: run {idx}: {exc}") from exc

    @_guard
    def add_runs(self, variant: str, rows: Iterable[Mapping[str, Any]]) -> int:
        """Store finished runs; returns how many were new.

        Each row is ``{"run_index": int, "seed": int, "metrics": {...}, "record": {...}}``.
        Rows are written ``chunk_size`` per transaction, so a kill loses at most the chunk in
        flight and never leaves half a run. Re-adding a run that is already stored with the same
        seed, metrics and record is a no-op (a resumed worker may resend its last chunk); a
        different one raises, because two different results for one seed mean the simulation
        is not deterministic or the store is being fed by the wrong batch. Chunks committed before
        such an error stay committed.

        Raises:
            StoreError: unknown variant, malformed row, or a conflicting duplicate.
        """
        row = self._db.execute("SELECT config_hash FROM variant WHERE name = ?", (variant,)).fetchone()
        if row is None:
            raise StoreError(f"{self.path}: unknown variant {variant!r}; add_variant() it first")
        digest = row[0]
        inserted = 0
        chunk: list[tuple] = []
        for r in rows:
            chunk.append((*self._encode_row(variant, r), self._encode_trajectory(variant, r)))
            if len(chunk) >= self.chunk_size:
                inserted += self._write_chunk(variant, digest, __version__, chunk)
                chunk = []
        if chunk:
            inserted += self._write_chunk(variant, digest, __version__, chunk)
        return inserted

    def _encode_trajectory(self, variant: str, row: Mapping[str, Any]) -> tuple | None:
        """A row's ``trajectory`` (an :class:`OccupantTrajectory`) as the table's values, or ``None``."""
        t = row.get("trajectory")
        if t is None:
            return None
        where = f"{self.path}: variant {variant!r}: run {row.get('run_index')!r}"
        if not isinstance(t, OccupantTrajectory):
            raise StoreError(f"{where}: trajectory must be an OccupantTrajectory, got {type(t).__name__}")
        try:
            return encode_trajectory(t)
        except ValueError as exc:
            raise StoreError(f"{where}: {exc}") from None

    def _write_chunk(self, variant: str, digest: str, version: str, chunk: list[tuple]) -> int:
        created = _now()
        with self._transaction() as db:
            before = db.total_changes
            db.executemany(
                "INSERT OR IGNORE INTO run (variant, run_index, seed, metrics, record, config_hash, version, created)"
                " VALUES (?, ?, ?, ?, ?, ?, ?, ?)",
                [(variant, idx, seed, m, rec, digest, version, created) for idx, seed, m, rec, _ in chunk],
            )
            inserted = db.total_changes - before
            if inserted < len(chunk):  # some were already there: they must be the same run
                for idx, seed, m, rec, _ in chunk:
                    stored = db.execute(
                        "SELECT seed, metrics, record FROM run WHERE variant = ? AND run_index = ?", (variant, idx)
                    ).fetchone()
                    if stored == (seed, m, rec):
                        continue
                    differs = [
                        name
                        for name, old, new in (
                            ("seed", stored[0], seed),
                            ("metrics", stored[1], m),
                            ("record", stored[2], rec),
                        )
                        if old != new and (name == "seed" or json.loads(old) != json.loads(new))
                    ]
                    if differs:  # 1 and 1.0 are the same number, not a conflict
                        raise StoreError(
                            f"{self.path}: variant {variant!r}: run {idx} is already stored with "
                            f"different {' and '.join(differs)}; refusing to overwrite"
                        )
            traj = [(variant, idx, *t) for idx, *_, t in chunk if t is not None]
            if traj:  # with its run, in the same transaction; a run recorded again is the same run
                db.executemany(
                    "INSERT OR IGNORE INTO trajectory (variant, run_index, frame_dt, frames, occupants, "
                    "xy, state) VALUES (?, ?, ?, ?, ?, ?, ?)",
                    traj,
                )
        return inserted

    @staticmethod
    def _has_trajectories(db) -> bool:
        return (
            db.execute("SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = 'trajectory'").fetchone()
            is not None
        )

    @_guard
    def trajectory_runs(self, variant: str) -> set[int]:
        """Run indices of ``variant`` whose occupants' trajectories are stored."""
        if not self._has_trajectories(self._db):
            return set()
        return {r[0] for r in self._db.execute("SELECT run_index FROM trajectory WHERE variant = ?", (variant,))}

    @_guard
    def trajectories(self, variant: str, run_indices: Iterable[int] | None = None) -> dict[int, OccupantTrajectory]:
        """The stored occupants' trajectories of ``variant`` (all, or those of ``run_indices``), by run index.

        Raises:
            StoreError: a blob does not decode to the shape its row states (a damaged file).
        """
        if not self._has_trajectories(self._db):
            return {}
        wanted = None if run_indices is None else {int(i) for i in run_indices}
        out = {}
        for idx, dt, frames, n, xy, state in self._db.execute(
            "SELECT run_index, frame_dt, frames, occupants, xy, state FROM trajectory WHERE variant = ? "
            "ORDER BY run_index",
            (variant,),
        ):
            if wanted is not None and idx not in wanted:
                continue
            try:
                out[idx] = decode_trajectory(idx, dt, frames, n, xy, state)
            except ValueError as exc:
                raise StoreError(f"{self.path}: variant {variant!r}: run {idx}: damaged trajectory ({exc})") from None
        return out

    @_guard
    def runs(self, variant: str, *, records: bool = True) -> list[dict[str, Any]]:
        """A variant's runs ordered by run_index, JSON decoded (``records=False`` skips the big part)."""
        cols = "run_index, seed, metrics, config_hash, version, created" + (", record" if records else "")
        out = []
        for row in self._db.execute(f"SELECT {cols} FROM run WHERE variant = ? ORDER BY run_index", (variant,)):
            d = {
                "variant": variant,
                "run_index": row[0],
                "seed": _from_sql(row[1]),
                "metrics": json.loads(row[2]),
                "config_hash": row[3],
                "version": row[4],
                "created": row[5],
            }
            if records:
                d["record"] = json.loads(row[6])
            out.append(d)
        return out

    def metric(self, variant: str, key: str) -> list[float | None]:
        """One metric of a variant's runs in run order (``None`` where it was missing/NaN)."""
        return [r["metrics"].get(key) for r in self.runs(variant, records=False)]

    @_guard
    def numbers(self, variant: str, key: str, *, start: int = 0, stop: int | None = None) -> list[float | None]:
        """A numeric metric of the stored runs with ``start <= run_index < stop``, in run order, read
        by SQLite (``json_extract``) without decoding the rows: what a search reads after every round.

        ``None`` where the metric is missing or not a number (a NaN is stored as null).
        """
        path = '$."' + key.replace('"', "") + '"'
        cur = self._db.execute(
            "SELECT CASE WHEN json_type(metrics, ?) IN ('integer', 'real') THEN json_extract(metrics, ?) END "
            "FROM run WHERE variant = ? AND run_index >= ? AND run_index < ? ORDER BY run_index",
            (path, path, variant, int(start), 2**62 if stop is None else int(stop)),
        )
        return [v for (v,) in cur]

    @_guard
    def check(self) -> None:
        """Verify the file's structure (``PRAGMA quick_check``); a resumed batch calls this first.

        Raises:
            StoreError: the file is damaged (for example overwritten or truncated by hand).
        """
        problems = [r[0] for r in self._db.execute("PRAGMA quick_check")]
        if problems != ["ok"]:
            raise StoreError(f"{self.path}: run store is damaged: {problems[0]}")

    @_guard
    def count(self, variant: str | None = None) -> int:
        """Number of stored runs, of one variant or all."""
        if variant is None:
            return self._db.execute("SELECT COUNT(*) FROM run").fetchone()[0]
        return self._db.execute("SELECT COUNT(*) FROM run WHERE variant = ?", (variant,)).fetchone()[0]

    @_guard
    def to_csv(self, path: str | os.PathLike) -> Path:
        """Write one row per run (variant order, then run_index): variant, run_index, seed, metrics.

        Metric columns are the sorted union of metric keys; missing values are empty cells,
        nested values JSON text. No timestamps, so equal stores give byte-identical files.
        The file appears only once complete.
        """
        out = Path(path)
        if not out.parent.is_dir():
            raise StoreError(f"{out}: folder {out.parent} does not exist")
        rows = list(
            self._db.execute(
                "SELECT r.variant, r.run_index, r.seed, r.metrics FROM run r JOIN variant v ON v.name = r.variant "
                "ORDER BY v.rowid, r.run_index"
            )
        )
        decoded = [(v, i, _from_sql(s), json.loads(m)) for v, i, s, m in rows]
        keys = sorted({k for *_, m in decoded for k in m})
        with atomic_output(out) as tmp, open(tmp, "w", newline="", encoding="utf-8") as fh:
            w = csv.writer(fh, lineterminator="\n")
            w.writerow(["variant", "run_index", "seed", *keys])
            for v, i, s, m in decoded:
                w.writerow([v, i, s, *(_cell(m.get(k)) for k in keys)])
        return out


def _cell(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, (dict, list)):
        return json.dumps(value, sort_keys=True, separators=(",", ":"))
    return value
