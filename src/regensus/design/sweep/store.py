"""The dataset folder: ``manifest.json`` (with a record per finished chunk), ``data/chunk-<i>.parquet``,
the lock file ``sweep.lock``, and loading with every chunk verified against its record.

Integrity rules (docs/howto-dask-sweep.md §4):

- A chunk is written under a temporary name unique to the run (``.chunk-<i>.parquet.<run id>.tmp``); its
  row count, size and SHA-256 are recorded in ``manifest.json`` (written atomically), and only then is it
  renamed to ``chunk-<i>.parquet``. A chunk file without a record, or whose bytes do not match its
  record, is never used: a resumed run recomputes it, :func:`load_sweep` refuses it.
- The manifest records the spec, its hash and what follows from it (design and chunk counts, columns);
  each is checked against the others before the folder is resumed or read.
- Each chunk's record holds the ``command`` of the run that computed it (the command line, or a description
  of the API call); a record without one (a manifest of an earlier version) reads as "not recorded".
- One run writes a folder at a time: ``sweep.lock``, created with ``O_CREAT | O_EXCL``, holds the owner's
  pid, host and run id. A lock whose owner is no longer running on this host is taken over.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import socket
import time
import uuid
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from regensus.design.sweep.spec import FORMAT, SweepSpec
from regensus.errors import InputFileError, OutputError, RegensusError, SettingsError

MANIFEST = "manifest.json"
LOCK = "sweep.lock"
#: a manifest larger than this is not read (MAX_CHUNKS records and a MAX_VALUES spec are well below it)
MAX_MANIFEST_BYTES = 256 * 1024**2
SHA256_PATTERN = r"^[0-9a-f]{64}$"
#: longest command kept in a chunk record [characters] (a longer one is cut, ending in "…")
MAX_COMMAND_CHARS = 2000
#: what :func:`chunk_commands` shows for a chunk whose record has no command (an earlier manifest)
NOT_RECORDED = "not recorded"


def chunk_path(out: Path, index: int) -> Path:
    """The Parquet file of chunk ``index`` in the dataset folder ``out``."""
    return Path(out) / "data" / f"chunk-{index:06d}.parquet"


def new_run_id() -> str:
    """A fresh run id (12 hex digits): part of every temporary file name of the run."""
    return uuid.uuid4().hex[:12]


def temp_path(final: Path, run_id: str) -> Path:
    """The temporary name under which run ``run_id`` writes ``final`` (hidden, ends in ``.tmp``)."""
    return final.with_name(f".{final.name}.{run_id}.tmp")


def write_failed(e: OSError, path: Path) -> OutputError:
    """The one-line error of a failed write, with the fix."""
    from regensus.files import os_error_message

    return OutputError(f"{os_error_message(e, path)}; then rerun the sweep to resume it")


def write_json_atomic(path: Path, data: dict, run_id: str = "") -> None:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace`` (readers never see half)."""
    tmp = temp_path(path, run_id or f"p{os.getpid()}")
    try:
        tmp.write_text(json.dumps(data, indent=2), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise write_failed(e, path) from None


def file_digest(path: Path) -> tuple[int, str]:
    """Size [bytes] and SHA-256 (hex) of the file ``path``."""
    with open(path, "rb") as f:
        h = hashlib.file_digest(f, "sha256")
        return f.tell(), h.hexdigest()


@dataclass(frozen=True)
class ChunkFile:
    """A chunk written under its temporary name, not yet recorded nor renamed."""

    index: int
    rows: int
    size: int  #: [bytes]
    sha256: str
    temp: str  #: temporary file name (in ``data/``)
    failed: int = 0  #: designs whose result failed its own check (harvester sweeps; not recorded)
    #: plausibility warnings raised while computing the chunk, each once, in order (not recorded)
    warnings: tuple[str, ...] = ()

    def record(self) -> dict:
        return {"rows": self.rows, "size": self.size, "sha256": self.sha256}


def write_chunk(out: Path, index: int, columns: dict[str, np.ndarray], run_id: str, failed: int = 0) -> ChunkFile:
    """Write chunk ``index``'s columns under the temporary name of run ``run_id``; return its record.

    Raises :class:`OutputError` (with the path and the fix) when the disk is full or the folder is not
    writable. The caller records the chunk in the manifest, then renames it (:func:`commit_chunks`).
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    tmp = temp_path(chunk_path(out, index), run_id)
    table = pa.table(columns)  # zero-copy from the numpy columns
    try:
        # floats of a sweep neither repeat nor compress: dictionary encoding and compression would triple the
        # write time
        pq.write_table(table, tmp, compression="none", use_dictionary=False)
        size, digest = file_digest(tmp)
    except OSError as e:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise write_failed(e, tmp.parent) from None
    return ChunkFile(index, table.num_rows, size, digest, tmp.name, failed)


# ------------------------------------------------------------------------------------------------ manifest
class ChunkRecord(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)
    rows: int = Field(ge=0)
    size: int = Field(ge=0)
    sha256: str = Field(pattern=SHA256_PATTERN)
    #: the command of the run that computed the chunk (absent in manifests of earlier versions)
    command: str | None = Field(default=None, max_length=MAX_COMMAND_CHARS)


class ManifestModel(BaseModel):
    """The schema of ``manifest.json`` (checked before any of it is used)."""

    model_config = ConfigDict(extra="allow", strict=True)
    format: str
    spec_hash: str = Field(pattern=SHA256_PATTERN)
    title: str
    analysis: str
    n_designs: int = Field(ge=1)
    chunk_size: int = Field(ge=1)
    n_chunks: int = Field(ge=1)
    parameters: list[str]
    outputs: list[str]
    spec: dict[str, Any]
    regensus_version: str
    complete: bool
    chunks: dict[str, ChunkRecord] = Field(default_factory=dict)


def damaged(mpath: Path, detail: str, fix: str) -> InputFileError:
    return InputFileError(f"manifest '{mpath}' is damaged ({detail}): {fix}")


def read_manifest(out: Path, fix: str) -> dict:
    """``out/manifest.json`` parsed and checked against its schema (format first); :class:`InputFileError`
    in one line, ending with ``fix``, for anything else."""
    mpath = Path(out) / MANIFEST
    try:
        with open(mpath, "rb") as f:
            raw = f.read(MAX_MANIFEST_BYTES + 1)  # bounded: a device or a huge file is not read to its end
        if len(raw) > MAX_MANIFEST_BYTES:
            raise damaged(mpath, f"larger than {MAX_MANIFEST_BYTES // 1024**2} MiB", fix)
        m = json.loads(raw.decode("utf-8"))
    except FileNotFoundError:
        raise InputFileError(f"'{out}' is not a sweep folder (no {MANIFEST})") from None
    except IsADirectoryError:
        raise damaged(mpath, "it is a folder", fix) from None
    except (OSError, UnicodeDecodeError) as e:
        raise InputFileError(f"cannot read '{mpath}': {getattr(e, 'strerror', None) or e}: {fix}") from None
    except (json.JSONDecodeError, RecursionError):
        raise damaged(mpath, "not valid JSON", fix) from None
    if not isinstance(m, dict):
        raise damaged(mpath, f"a JSON {type(m).__name__}, not an object", fix)
    if isinstance(m.get("format"), str) and m["format"] != FORMAT:
        raise InputFileError(
            f"sweep folder '{out}' is of format {m['format'][:40]!r}, written by another regensus version "
            f"(this one writes {FORMAT!r}): {fix}"
        )
    try:
        ManifestModel.model_validate(m)
    except ValidationError as e:
        err = e.errors()[0]
        loc = ".".join(str(x) for x in err["loc"]) or "top level"
        raise damaged(mpath, f"{loc}: {err['msg']}", fix) from None
    return m


def spec_hash_of(relevant: dict) -> str:
    """The hash :attr:`SweepSpec.spec_hash` gives for the results-relevant dict ``relevant``."""
    return hashlib.sha256(json.dumps(relevant, sort_keys=True).encode()).hexdigest()


def manifest_fields(spec: SweepSpec) -> dict:
    """The manifest's fields that follow from the spec (checked on resume and on load)."""
    return {
        "analysis": spec.analysis,
        "n_designs": spec.n_designs,
        "chunk_size": spec.effective_chunk_size,
        "n_chunks": spec.n_chunks,
        "parameters": list(spec.names),
        "outputs": spec.outputs(),
    }


def check_consistent(m: dict, out: Path, fix: str) -> SweepSpec:
    """Check a schema-valid manifest against itself: its spec against its ``spec_hash``, its counts and
    columns against its spec, its chunk records' keys and row counts. Returns the recorded spec."""
    mpath = Path(out) / MANIFEST
    if spec_hash_of(m["spec"]) != m["spec_hash"]:
        raise damaged(mpath, "its spec does not match its spec_hash: it was edited", fix)
    try:
        spec = SweepSpec.from_relevant(m["spec"], source=f"spec in '{mpath}'")
    except RegensusError as e:
        raise damaged(mpath, f"its spec is not valid: {e}", fix) from None
    for key, want in manifest_fields(spec).items():
        if m[key] != want:
            shown = m[key] if isinstance(m[key], int) else "a different value"
            raise damaged(mpath, f"{key} is {shown} but its spec gives {want}: it was edited", fix)
    for key, rec in m["chunks"].items():
        if not (key.isdigit() and str(int(key)) == key and int(key) < spec.n_chunks):
            raise damaged(mpath, f"chunk record '{key[:20]}' is not a chunk index below {spec.n_chunks}", fix)
        rows = spec.chunk_length(int(key)) * spec.rows_per_design
        if rec["rows"] != rows:
            raise damaged(mpath, f"chunk {key} records {rec['rows']} rows, not its {rows}", fix)
    return spec


def prepare_output(spec: SweepSpec, out: str | Path) -> dict:
    """Create or check ``out/manifest.json``; refuse a folder holding a different sweep or a damaged or
    edited manifest. Returns the manifest (a dict)."""
    from regensus.files import output_folder
    from regensus.version import __version__

    out = output_folder(out, "sweep output folder")
    output_folder(out / "data", "sweep data folder")
    mpath = out / MANIFEST
    fix = f"delete the folder '{out}' or choose another --output"
    if mpath.exists() or mpath.is_symlink():
        old = read_manifest(out, fix)
        if old["spec_hash"] != spec.spec_hash:
            new, was = spec.relevant(), old["spec"]
            diff = sorted(k for k in set(new) | set(was) if new.get(k) != was.get(k))
            raise SettingsError(
                f"output folder '{out}' holds a different sweep (differs in: {', '.join(diff) or 'spec hash'}"
                f"{'; it was written by another regensus version' if 'results_revision' in diff else ''}"
                "): choose another --output or delete that folder"
            )
        check_consistent(old, out, fix)
        return old
    if any((out / "data").glob("chunk-*.parquet")):
        raise SettingsError(f"output folder '{out}' has chunk files but no {MANIFEST}: choose another --output")
    manifest = {
        "format": FORMAT,
        "spec_hash": spec.spec_hash,
        "title": spec.title,
        **manifest_fields(spec),
        "spec": spec.relevant(),
        "regensus_version": __version__,
        "complete": False,
        "chunks": {},
    }
    write_json_atomic(mpath, manifest)
    return manifest


def chunk_problem(out: Path, index: int, record: dict | None) -> str | None:
    """Why chunk ``index`` cannot be used (``None`` if its file matches its record)."""
    path = chunk_path(out, index)
    if record is None:
        return "not recorded in the manifest" if path.exists() else "not computed yet"
    try:
        if path.stat().st_size != record["size"]:
            return "hash mismatch"
        size, digest = file_digest(path)
    except FileNotFoundError:
        return "file missing"
    except OSError as e:
        return f"unreadable ({e.strerror or e})"
    return None if (size, digest) == (record["size"], record["sha256"]) else "hash mismatch"


def verify_chunks(spec: SweepSpec, out: str | Path, manifest: dict) -> dict[int, str]:
    """Chunks of ``spec`` that must be computed, with the reason; the others match their records."""
    out = Path(out)
    recs = manifest.get("chunks", {})
    todo = {}
    for i in range(spec.n_chunks):
        why = chunk_problem(out, i, recs.get(str(i)))
        if why is not None:
            todo[i] = why
    return todo


def missing_chunks(spec: SweepSpec, out: str | Path) -> list[int]:
    """Chunks of ``spec`` in ``out`` without a file that matches its manifest record (all, if no manifest)."""
    out = Path(out)
    if not (out / MANIFEST).exists():
        return list(range(spec.n_chunks))
    return sorted(verify_chunks(spec, out, read_manifest(out, f"delete the folder '{out}'")))


def record_command(command: str) -> str:
    """``command`` as a chunk record keeps it: at most :data:`MAX_COMMAND_CHARS` characters."""
    return command if len(command) <= MAX_COMMAND_CHARS else command[: MAX_COMMAND_CHARS - 1] + "…"


def commit_chunks(out: Path, manifest: dict, done: list[ChunkFile], run_id: str, command: str | None = None) -> None:
    """Record ``done`` in the manifest (one atomic write), each with ``command`` (the run's command line) when
    given, then rename each to its final name."""
    if not done:
        return
    recs = manifest["chunks"]
    extra = {} if command is None else {"command": record_command(command)}
    for c in done:
        recs[str(c.index)] = {**c.record(), **extra}
    manifest["chunks"] = dict(sorted(recs.items(), key=lambda kv: int(kv[0])))
    write_json_atomic(out / MANIFEST, manifest, run_id)
    for c in done:
        final = chunk_path(out, c.index)
        try:
            os.replace(final.with_name(c.temp), final)
        except OSError as e:
            raise write_failed(e, final) from None


def chunk_commands(manifest: dict) -> list[tuple[str, int]]:
    """The distinct commands that computed the manifest's recorded chunks, with how many chunks each, in the order
    of the first chunk each computed; :data:`NOT_RECORDED` for records without a command (earlier manifests)."""
    counts: dict[str, int] = {}
    for _, rec in sorted(manifest.get("chunks", {}).items(), key=lambda kv: int(kv[0])):
        cmd = rec.get("command") or NOT_RECORDED
        counts[cmd] = counts.get(cmd, 0) + 1
    return list(counts.items())


def remove_temps(out: Path, run_id: str | None = None) -> int:
    """Delete the temporary files of run ``run_id`` (``None``: of every run; call it only holding the
    lock, when every other run's are stale). Returns how many were deleted."""
    pattern = f".*.{run_id}.tmp" if run_id else ".*.tmp"
    n = 0
    for folder in (out, out / "data"):
        for p in folder.glob(pattern):
            if p.name.startswith((".chunk-", f".{MANIFEST}.")):
                with contextlib.suppress(FileNotFoundError):
                    p.unlink()
                    n += 1
    return n


def free_bytes(path: Path) -> int:
    """Free disk space at ``path`` [bytes] (for the caller, not root)."""
    import shutil

    return shutil.disk_usage(path).free


# ---------------------------------------------------------------------------------------------------- lock
def process_start(pid: int) -> int | None:
    """Start time of process ``pid`` (clock ticks after boot, from /proc; None where unknown)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as f:
            return int(f.read().rsplit(")", 1)[1].split()[19])
    except (OSError, IndexError, ValueError):
        return None


def owner_running(holder: dict) -> bool | None:
    """Whether the lock ``holder`` is still running: True/False on this host, None for another host."""
    if holder.get("host") != socket.gethostname():
        return None
    pid = holder.get("pid")
    if not isinstance(pid, int) or isinstance(pid, bool) or pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # another user's process: it exists
    started = holder.get("process_start")
    now = process_start(pid)
    return not (isinstance(started, int) and now is not None and now != started)  # a reused pid: stale


def read_lock(path: Path) -> tuple[str | None, dict | None]:
    """The lock file's text (None if there is none) and its JSON object (None if empty, half-written or not
    an object)."""
    try:
        with open(path, "rb") as f:
            text = f.read(4096).decode("utf-8", errors="replace")
    except FileNotFoundError:
        return None, None
    except OSError:  # a folder, unreadable
        return "", None
    try:
        holder = json.loads(text)
    except (json.JSONDecodeError, RecursionError):
        return text, None
    return text, holder if isinstance(holder, dict) else None


def describe(holder: dict) -> str:
    return f"pid {holder.get('pid')} on host {str(holder.get('host'))[:64]}, started {str(holder.get('started'))[:32]}"


def acquire_lock(out: Path, run_id: str, note) -> Path:
    """Create ``out/sweep.lock`` for this run (``O_CREAT | O_EXCL``), or raise :class:`SettingsError`
    naming the running owner; take over a stale lock (owner not running on this host), saying so via
    ``note(text)``."""
    path = Path(out) / LOCK
    me = {
        "pid": os.getpid(),
        "host": socket.gethostname(),
        "run_id": run_id,
        "started": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "process_start": process_start(os.getpid()),
    }
    in_use = "wait for it to finish or choose another --output"
    for attempt in range(20):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            text, holder = read_lock(path)
            if text is None:  # removed meanwhile: try again
                continue
            if holder is None:  # being written right now, or damaged
                if attempt < 10:
                    time.sleep(0.05)
                    continue
                raise SettingsError(
                    f"output folder '{out}' has a damaged lock file '{path}': if no sweep is writing to this "
                    "folder, delete that file and rerun"
                ) from None
            running = owner_running(holder)
            if running is None:
                raise SettingsError(
                    f"output folder '{out}' is in use by another sweep ({describe(holder)}): {in_use}; "
                    f"if that run is no longer running, delete '{path}'"
                ) from None
            if running:
                raise SettingsError(
                    f"output folder '{out}' is in use by another sweep ({describe(holder)}): {in_use}"
                ) from None
            # stale: move it aside atomically (of two runs taking it over, one gets it), then check we moved
            # the stale lock and not a fresh one that replaced it meanwhile
            aside = path.with_name(f".{LOCK}.{run_id}.stale")
            try:
                os.rename(path, aside)
            except FileNotFoundError:
                continue
            except OSError as e:
                raise write_failed(e, path) from None
            moved = read_lock(aside)[0]
            if moved != text:  # someone else's fresh lock: put it back unless yet another exists
                with contextlib.suppress(OSError):
                    os.link(aside, path)
                aside.unlink(missing_ok=True)
                continue
            aside.unlink(missing_ok=True)
            note(f"took over the stale lock of a sweep no longer running ({describe(holder)})")
            continue
        except OSError as e:
            raise write_failed(e, path) from None
        try:
            with os.fdopen(fd, "w", encoding="utf-8") as f:
                f.write(json.dumps(me))
        except OSError as e:
            path.unlink(missing_ok=True)
            raise write_failed(e, path) from None
        return path
    raise SettingsError(f"output folder '{out}': could not take its lock '{path}': {in_use}")


def release_lock(out: Path, run_id: str) -> None:
    """Delete ``out/sweep.lock`` if it is this run's."""
    path = Path(out) / LOCK
    _, holder = read_lock(path)
    if holder and holder.get("run_id") == run_id:
        path.unlink(missing_ok=True)


# ---------------------------------------------------------------------------------------------------- load
def read_chunk(out: Path, index: int, record: dict, spec: SweepSpec):
    """Chunk ``index`` as a pyarrow Table, its bytes checked against ``record`` and its columns, rows and
    design ids against ``spec``; :class:`InputFileError` naming the chunk otherwise."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = chunk_path(out, index)
    fix = "rerun the sweep to recompute it"

    def bad(why: str) -> InputFileError:
        return InputFileError(f"sweep folder '{out}': chunk {index} ('{path.name}') {why}: {fix}")

    try:
        if path.stat().st_size != record["size"]:
            raise bad("does not match its manifest record (hash mismatch)")
        with open(path, "rb") as f:
            data = f.read(record["size"] + 1)
    except FileNotFoundError:
        raise bad("is missing") from None
    except OSError as e:
        raise bad(f"cannot be read ({e.strerror or e})") from None
    if len(data) != record["size"] or hashlib.sha256(data).hexdigest() != record["sha256"]:
        raise bad("does not match its manifest record (hash mismatch)")
    try:
        table = pq.read_table(pa.BufferReader(data))
    except (pa.ArrowException, OSError, ValueError):
        raise bad("is not a readable Parquet file") from None
    if table.column_names != spec.columns:
        raise bad("has other columns than its sweep's")
    cs = spec.effective_chunk_size
    start, stop = index * cs, min((index + 1) * cs, spec.n_designs)
    ids = np.repeat(np.arange(start, stop, dtype=np.int64), spec.rows_per_design)
    got = table.column("design").to_numpy()
    if got.shape != ids.shape or not np.array_equal(got, ids):
        raise bad(f"does not hold designs {start}..{stop - 1} once each (duplicated or out-of-range design ids)")
    return table


def load_sweep(out: str | Path, allow_partial: bool = False):
    """The dataset as one DataFrame, chunks in order (rows by ``design``), every chunk verified.

    Parameters
    ----------
    out : str or path-like
        The sweep's output folder.
    allow_partial : bool, default False
        Return the chunks finished so far of a sweep that is not complete (otherwise refused).

    Returns
    -------
    pandas.DataFrame
        Columns ``design``, the swept parameters, the outputs.

    Raises
    ------
    InputFileError
        No sweep folder; a damaged, edited or other-format manifest; a chunk whose file is missing or
        does not match its record (size, SHA-256), or whose columns, rows or design ids are not its
        sweep's; an incomplete sweep without ``allow_partial``.
    SettingsError
        Not enough memory to hold the dataset.
    """
    import pyarrow as pa

    from regensus.checks import require_memory

    if not isinstance(out, (str, os.PathLike)):
        raise InputFileError(f"sweep folder must be a path (str or pathlib.Path), got {type(out).__name__}")
    if not isinstance(allow_partial, bool):
        raise InputFileError(f"allow_partial must be True or False, got {type(allow_partial).__name__}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputFileError(f"'{out}' is a file, not a sweep folder")
    fix = "rerun the sweep into a new folder"
    m = read_manifest(out, fix)
    spec = check_consistent(m, out, fix)
    recs = m["chunks"]
    have = [i for i in range(spec.n_chunks) if str(i) in recs]
    if not m["complete"] or len(have) < spec.n_chunks:
        if m["complete"]:
            raise InputFileError(
                f"sweep folder '{out}': its manifest says complete but records {len(have)} of {spec.n_chunks} "
                f"chunks: {fix}"
            )
        if allow_partial:  # a recorded chunk is renamed just after its record is written
            have = [i for i in have if chunk_path(out, i).exists()]
        if not have:
            raise InputFileError(f"sweep folder '{out}' has no finished chunks yet")
        if not allow_partial:
            raise InputFileError(
                f"sweep folder '{out}' is incomplete ({len(have)} of {spec.n_chunks} chunks finished): rerun the "
                "sweep to finish it, or load_sweep(..., allow_partial=True) for the finished chunks"
            )
    rows = sum(recs[str(i)]["rows"] for i in have)
    size = sum(recs[str(i)]["size"] for i in have)
    # the chunk tables (about the files' size) and the DataFrame built from them, with a chunk's bytes
    require_memory(2.2 * size + 8 * rows, f"loading the sweep '{out}'", "read data/*.parquet a few at a time")
    tables = [read_chunk(out, i, recs[str(i)], spec) for i in have]
    return pa.concat_tables(tables).to_pandas() if len(tables) > 1 else tables[0].to_pandas()
