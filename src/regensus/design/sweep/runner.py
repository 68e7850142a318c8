"""Running a sweep: one task per chunk to compute, in this process or on Dask; what the run did.

Where the chunks are computed (the engine): ``serial=True`` (``--serial``) in this process; a given
``scheduler`` or ``client`` always on that cluster; ``engine="dask"`` on a local cluster; by default
(``engine="auto"``) in this process unless :func:`~regensus.design.sweep.cluster.choose_engine`
estimates, from the time of the first chunk computed here, that a local cluster saves time.

The run holds the folder's lock (:func:`~regensus.design.sweep.store.acquire_lock`) from start to end,
verifies every recorded chunk against its SHA-256 before it skips it, and records each chunk it computes
in the manifest before renaming it into place (:func:`~regensus.design.sweep.store.commit_chunks`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import json
import math
import numbers
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from regensus.checks import collected_plausibility, plausibility
from regensus.design.sweep.chunks import chunk_columns, dataset_bytes, process_memory_bytes
from regensus.design.sweep.cluster import CLUSTER_STARTUP_S, choose_engine, local_cluster, warm_process, warm_workers
from regensus.design.sweep.harvester import failed_designs
from regensus.design.sweep.spec import SweepSpec
from regensus.design.sweep.store import (
    MANIFEST,
    ChunkFile,
    acquire_lock,
    chunk_commands,
    chunk_path,
    commit_chunks,
    free_bytes,
    new_run_id,
    prepare_output,
    release_lock,
    remove_temps,
    verify_chunks,
    write_chunk,
    write_json_atomic,
)
from regensus.errors import OutputError, ParameterError, RegensusError, ResultCheckError, SettingsError

#: seconds to wait for a Dask scheduler without workers to get one before refusing
WORKER_WAIT_S = 10.0
#: the largest scheduler file read [bytes] (Dask writes about 300 B)
SCHEDULER_FILE_MAX_BYTES = 1_000_000
#: the longest ``--wait-workers`` [s]: a day (a batch queue may take hours to start a worker job)
MAX_WORKER_WAIT_S = 86400.0
#: values of ``run_sweep(engine=...)`` / ``regensus sweep --engine``
ENGINES = ("auto", "serial", "dask")


@functools.lru_cache(maxsize=8)
def spec_from_json(text: str) -> SweepSpec:
    """The spec a task received as JSON (parsed once per worker and spec)."""
    return SweepSpec.parse(json.loads(text))


def run_chunk_task(spec_json: str, index: int, out_dir: str, run_id: str) -> ChunkFile:
    """Compute chunk ``index`` and write it under run ``run_id``'s temporary name (the Dask task).

    Returns its :class:`~regensus.design.sweep.store.ChunkFile` (rows, size, SHA-256, temporary name, and
    the plausibility warnings its computation raised, each once); the caller records and renames it and
    raises the warnings in its own process.
    """
    spec = spec_from_json(spec_json)
    with collected_plausibility() as raised:  # returned with the chunk, not left in a worker's log
        columns = chunk_columns(spec, index)
    chunk = write_chunk(Path(out_dir), index, columns, run_id, failed_designs(columns))
    rows = spec.chunk_length(index) * spec.rows_per_design
    if chunk.rows != rows:
        raise ResultCheckError(f"sweep chunk {index}: {chunk.rows} rows computed, not its {rows}")
    return dataclasses.replace(chunk, warnings=tuple(raised))


def available_cpus() -> int:
    """CPUs this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


@dataclass(frozen=True)
class SweepRun:
    """What one invocation of :func:`run_sweep` did."""

    output: str  #: dataset folder (chunks in ``data/``)
    n_designs: int
    n_chunks: int
    chunks_computed: int  #: computed by this run
    chunks_skipped: int  #: already on disk
    elapsed_s: float  #: wall time of the run, cluster start-up included [s]
    startup_s: (
        float  #: of which starting or connecting to a cluster and loading the kernels (on its workers, or here) [s]
    )
    designs_computed: int  #: designs evaluated by this run
    evaluations: int  #: design × frequency evaluations (harmonic) or designs, of this run
    scheduler: str  #: "serial", "local cluster (N workers)" or the address
    chunks_recomputed: int = 0  #: of chunks_computed, found on disk but bad (hash mismatch, missing, unrecorded)
    notes: tuple[str, ...] = field(default=())  #: what the run said on stderr (recomputed chunks, a stale lock)
    engine: str = "serial"  #: where the chunks were computed: "serial", "local-cluster" or "scheduler"
    engine_reason: str = ""  #: why (the option given, or the automatic rule's estimates)
    command: str = ""  #: this run's command, recorded with each chunk it computed
    #: the distinct commands that computed the dataset's chunks and how many each (``"not recorded"``: an earlier
    #: manifest), in the order of the first chunk each computed
    chunk_commands: tuple[tuple[str, int], ...] = field(default=())
    #: designs computed by this run whose result failed its own check (harvester sweeps: NaN outputs and the
    #: message in the ``check_error`` column)
    designs_failed: int = 0
    #: the plausibility warnings raised while computing this run's chunks (on its workers too), each once, in chunk
    #: order: the same list whichever engine computed them
    chunk_warnings: tuple[str, ...] = ()

    @property
    def designs_per_s(self) -> float:
        """Designs evaluated per second of computation (start-up excluded) [1/s]."""
        return self.designs_computed / max(self.elapsed_s - self.startup_s, 1e-12)

    @property
    def evaluations_per_s(self) -> float:
        """Design × frequency evaluations (harmonic; designs otherwise) per second of computation [1/s]."""
        return self.evaluations / max(self.elapsed_s - self.startup_s, 1e-12)

    def to_dict(self) -> dict:
        from dataclasses import asdict

        d = asdict(self)
        d["notes"] = list(self.notes)
        d["chunk_warnings"] = list(self.chunk_warnings)
        d["chunk_commands"] = [{"command": c, "chunks": n} for c, n in self.chunk_commands]
        return {**d, "designs_per_s": self.designs_per_s, "evaluations_per_s": self.evaluations_per_s}


def progress_bar(total: int, done: int, enabled: bool):
    """The sweep's rich progress bar: chunks done of all, designs/s, elapsed and remaining time."""
    from regensus.progress import bar_columns, bar_console, live_progress

    console = bar_console() if enabled else None  # on stderr, where the warnings are printed above it
    return live_progress(
        *bar_columns("sweep", "chunks", ("rate",)), console=console, disable=console is None, transient=False
    )


class Committer:
    """Records finished chunks in the manifest and renames them into place, in batches: a manifest write
    at most every ten times its own duration (every chunk for small manifests), and at the end."""

    def __init__(self, out: Path, manifest: dict, run_id: str, command: str | None = None):
        self.out, self.manifest, self.run_id, self.command = out, manifest, run_id, command
        self.pending: list[ChunkFile] = []
        self.committed = 0
        self.last = self.cost = 0.0

    def add(self, chunk: ChunkFile) -> None:
        self.pending.append(chunk)
        if time.perf_counter() - self.last >= 10 * self.cost:
            self.flush()

    def flush(self) -> None:
        if not self.pending:
            return
        t = time.perf_counter()
        done, self.pending = self.pending, []
        commit_chunks(self.out, self.manifest, done, self.run_id, self.command)
        self.committed += len(done)
        self.last = time.perf_counter()
        self.cost = self.last - t


def check_arguments(spec, out, scheduler, n_workers, serial, progress, client, engine="auto", command=None) -> None:
    """:class:`SettingsError` for arguments of :func:`run_sweep` of the wrong type."""

    def kind(x) -> str:
        return type(x).__name__

    if not isinstance(spec, SweepSpec):
        raise SettingsError(f"spec must be a SweepSpec (SweepSpec.from_toml or SweepSpec.parse), got {kind(spec)}")
    if not isinstance(out, (str, os.PathLike)):
        raise SettingsError(f"the output folder must be a path (str or pathlib.Path), got {kind(out)}")
    if scheduler is not None and not isinstance(scheduler, str):
        raise SettingsError(f"scheduler must be an address like 'tcp://HOST:8786', got {kind(scheduler)}")
    if n_workers is not None and (isinstance(n_workers, bool) or not isinstance(n_workers, int) or n_workers < 1):
        raise SettingsError(f"the number of workers must be an integer >= 1, got {n_workers!r:.40}")
    for name, v in (("serial", serial), ("progress", progress)):
        if not isinstance(v, bool):
            raise SettingsError(f"{name} must be True or False, got {kind(v)}")
    if client is not None:
        from distributed import Client

        if not isinstance(client, Client):
            raise SettingsError(f"client must be a distributed.Client, got {kind(client)}")
        if serial or scheduler:
            raise SettingsError("give one of client, scheduler and serial=True")
    if serial and scheduler:
        raise SettingsError("give either a scheduler or serial=True (--serial), not both")
    if not isinstance(engine, str) or engine not in ENGINES:
        raise SettingsError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r:.40}")
    if engine == "serial" and (scheduler or client is not None):
        raise SettingsError("give either a scheduler (or client) or engine 'serial', not both")
    if n_workers is not None and (serial or engine == "serial"):
        how = "serial=True (--serial)" if serial else "engine 'serial' (--engine serial)"
        raise SettingsError(
            f"n_workers (--workers) sizes a Dask cluster, but {how} computes in this process: give one of them"
        )
    if engine == "dask" and serial:
        raise SettingsError("give either serial=True (--serial) or engine 'dask', not both")
    if command is not None and not isinstance(command, str):
        raise SettingsError(
            f"command must be a string (the command line recorded with each chunk), got {kind(command)}"
        )


def describe_call(out, scheduler, n_workers, serial, client, engine) -> str:
    """The command recorded for a :func:`run_sweep` call that gave none: the call, its options and the script."""
    opts = [f"out={str(out)!r}"]
    if serial:
        opts.append("serial=True")
    if engine != "auto":
        opts.append(f"engine={engine!r}")
    if scheduler:
        opts.append(f"scheduler={scheduler!r}")
    if client is not None:
        opts.append("client=<distributed.Client>")
    if n_workers is not None:
        opts.append(f"n_workers={n_workers}")
    script = sys.argv[0] if sys.argv and sys.argv[0] else "python"
    return f"run_sweep(spec, {', '.join(opts)}) from {script}"


#: the dask settings that give a client its TLS files when no ``security`` is passed (``dask config``)
TLS_CONFIG = ("distributed.comm.tls.ca-file", "distributed.comm.tls.client.cert", "distributed.comm.tls.client.key")
#: what a ``tls://`` address needs, in the words of the CLI and of dask's config
TLS_FIX = (
    "give --tls-ca-file, --tls-cert and --tls-key (PEM files; run_sweep(security=distributed.Security(...))), or set "
    "dask's config distributed.comm.tls.ca-file, distributed.comm.tls.client.cert and distributed.comm.tls.client.key"
)


def check_cluster_arguments(scheduler, scheduler_file, wait_workers, security, serial, client, engine) -> None:
    """:class:`SettingsError` for :func:`run_sweep`'s scheduler connection arguments of the wrong type, or given to a
    run that does not read them (``scheduler_file``, ``wait_workers``, ``security``)."""
    if scheduler_file is not None:
        if not isinstance(scheduler_file, (str, os.PathLike)):
            raise SettingsError(
                f"scheduler_file must be a path (str or pathlib.Path), got {type(scheduler_file).__name__}"
            )
        if scheduler or client is not None:
            raise SettingsError("give one of --scheduler ADDRESS, --scheduler-file PATH and a client, not two")
    if isinstance(scheduler, str) and not scheduler.strip():
        raise SettingsError("--scheduler is empty: give the scheduler's address, e.g. tcp://HOST:8786, or leave it out")
    remote = bool(scheduler) or scheduler_file is not None
    if wait_workers is not None:
        if isinstance(wait_workers, bool) or not isinstance(wait_workers, numbers.Real):
            raise SettingsError(f"--wait-workers must be a number of seconds, got {type(wait_workers).__name__}")
        if not (math.isfinite(float(wait_workers)) and 0 <= float(wait_workers) <= MAX_WORKER_WAIT_S):
            raise SettingsError(
                f"--wait-workers must be seconds in [0, {MAX_WORKER_WAIT_S:g}] (a day), got {wait_workers!r:.40}"
            )
        if not remote and client is None:
            raise SettingsError(
                "--wait-workers is read only with --scheduler, --scheduler-file or a client (a local cluster starts "
                "its own workers): drop it"
            )
    if security is not None:
        from distributed import Security

        if not isinstance(security, Security):
            raise SettingsError(f"security must be a distributed.Security, got {type(security).__name__}")
        if not remote:
            raise SettingsError(
                "TLS settings (--tls-ca-file/--tls-cert/--tls-key, security) are read only with --scheduler or "
                "--scheduler-file (a client carries its own): drop them"
            )
    if remote and (serial or engine == "serial"):
        raise SettingsError("give either a scheduler (--scheduler-file) or --serial / engine 'serial', not both")


def tls_security(ca_file, cert, key):
    """The ``distributed.Security`` of the CLI's ``--tls-ca-file/--tls-cert/--tls-key`` (all three, or none: None)."""
    given = {"--tls-ca-file": ca_file, "--tls-cert": cert, "--tls-key": key}
    if all(v is None for v in given.values()):
        return None
    missing = [k for k, v in given.items() if v is None]
    if missing:
        raise SettingsError(
            f"TLS needs all of --tls-ca-file, --tls-cert and --tls-key (PEM files); missing {', '.join(missing)}"
        )
    for flag, v in given.items():
        if not Path(v).is_file():
            raise SettingsError(f"{flag} '{str(v)[:200]}' is not a file: give the PEM file's path")
    from distributed import Security

    return Security(
        tls_ca_file=str(ca_file), tls_client_cert=str(cert), tls_client_key=str(key), require_encryption=True
    )


def scheduler_address(scheduler_file) -> str:
    """The address in a scheduler file (the JSON ``dask scheduler --scheduler-file PATH`` writes)."""
    path = Path(scheduler_file)
    fix = "give the file `dask scheduler --scheduler-file PATH` writes (its scheduler must be running)"
    try:
        if path.exists() and not path.is_file():
            raise OSError("not a regular file")  # a folder, a FIFO or a device: never read
        if path.exists() and path.stat().st_size > SCHEDULER_FILE_MAX_BYTES:
            raise OSError(f"{path.stat().st_size} bytes, a scheduler file has < 1 kB")
        text = path.read_text(encoding="utf-8-sig")
    except FileNotFoundError:
        raise SettingsError(f"--scheduler-file '{str(path)[:200]}' does not exist: {fix}") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SettingsError(f"--scheduler-file '{str(path)[:200]}' cannot be read ({e}): {fix}") from None
    try:
        address = json.loads(text)["address"]
    except (ValueError, KeyError, TypeError, RecursionError):
        address = None
    if not isinstance(address, str) or not address:
        raise SettingsError(
            f"--scheduler-file '{str(path)[:200]}' is not a Dask scheduler file (JSON with an \"address\"): {fix}"
        )
    return address


def check_address(scheduler: str, security=None, what: str = "--scheduler"):
    """Check a scheduler's address and its TLS settings before anything is started or written; return the
    ``distributed.Security`` to connect with (None for a plain address). :class:`SettingsError` in one line.

    A ``tls://`` address needs TLS files: ``security`` (the CLI's ``--tls-*``), else dask's config
    (:data:`TLS_CONFIG`); TLS settings with another address are refused."""
    import ssl

    from distributed import Security
    from distributed.comm import parse_address
    from distributed.comm.registry import get_backend

    fix = "give it as tcp://HOST:PORT (or tls://HOST:PORT)"
    try:
        scheme, location = parse_address(scheduler)
        backend = get_backend(scheme)
        if scheme != "inproc":
            host, port = backend.get_address_host_port(location)
            if not host or not (isinstance(port, int) and 0 < port < 65536):
                raise ValueError(f"host '{host}', port {port}: a host and a port 1-65535 are needed")
    except (ValueError, TypeError) as e:
        raise SettingsError(f"{what} '{scheduler[:200]}' is not a Dask scheduler address ({e}): {fix}") from None
    except (NotImplementedError, ImportError) as e:
        raise SettingsError(
            f"{what} '{scheduler[:200]}': Dask's {scheme}:// transport cannot be used here ({type(e).__name__}"
            f"{': ' + str(e) if str(e) else ''}): {fix}"
        ) from None
    if scheme == "tls":
        sec: Any = security if security is not None else Security()  # Security() reads dask's config
        if not (sec.tls_ca_file and sec.tls_client_cert):
            raise SettingsError(
                f"the Dask scheduler '{scheduler[:200]}' is a tls:// address, but no TLS files are set: {TLS_FIX}"
            )
        try:
            sec.get_connection_args("client")  # loads the files: a wrong path or a bad PEM fails here
        except (OSError, ssl.SSLError, ValueError, TypeError) as e:
            raise SettingsError(f"the TLS files for '{scheduler[:200]}' cannot be used ({e}): {TLS_FIX}") from None
    elif security is not None:
        raise SettingsError(
            f"TLS settings were given, but the scheduler address '{scheduler[:200]}' is {scheme}://: give its "
            "tls:// address, or drop --tls-ca-file/--tls-cert/--tls-key"
        )
    else:
        sec = None
    return sec


def connect(scheduler: str, security=None, what: str = "--scheduler"):
    """A ``distributed.Client`` of the scheduler at ``scheduler`` (checked by :func:`check_address`);
    :class:`SettingsError` in one line."""
    from distributed import Client

    sec = check_address(scheduler, security, what)
    try:
        return Client(scheduler, timeout="10s", security=sec)
    except (OSError, TimeoutError, ValueError, TypeError) as e:
        hint = (
            ": check that --tls-ca-file is the CA of the scheduler's certificate and --tls-cert one it accepts"
            if sec is not None
            else ""
        )
        raise SettingsError(f"cannot reach the Dask scheduler at '{scheduler}': {e}{hint}") from None


def check_cluster(client, where: str, n_workers: int | None, spec: SweepSpec, wait_s: float | None = None) -> None:
    """Refuse a cluster without workers (the sweep would wait forever), fewer workers than ``n_workers``,
    or workers whose memory limit is below what a chunk needs. Waits up to ``wait_s`` (default
    :data:`WORKER_WAIT_S`) for the workers to join (one, or ``n_workers``): an adaptive or batch-queue cluster
    (dask-jobqueue, dask-kubernetes) starts with none."""
    wait_s = WORKER_WAIT_S if wait_s is None else float(wait_s)
    want = n_workers or 1
    workers = client.scheduler_info().get("workers", {})
    if len(workers) < want:
        try:
            client.wait_for_workers(want, timeout=wait_s if wait_s > 0 else 1e-3)
        except (TimeoutError, OSError):
            pass
        workers = client.scheduler_info(n_workers=-1).get("workers", {})
    if not workers:
        raise SettingsError(
            f"the Dask scheduler at {where} has no workers (waited {wait_s:g} s): start some with "
            "`dask worker ADDRESS --nthreads 1`, wait longer with --wait-workers SECONDS, or run with --serial"
        )
    if n_workers is not None and n_workers > len(workers):
        raise SettingsError(
            f"--workers {n_workers}: the Dask scheduler at {where} reports {len(workers)} workers after waiting "
            f"{wait_s:g} s; give at most {len(workers)}, wait longer with --wait-workers SECONDS, or leave --workers "
            "out (it sets the size of a local cluster)"
        )
    limits = [w.get("memory_limit") or 0 for w in workers.values()]
    need = process_memory_bytes(spec)
    if limits and min(limits) > 0 and need > min(limits):
        raise SettingsError(
            f"a chunk of this sweep needs about {need / 1024**3:.3g} GiB, more than the {min(limits) / 1024**3:.3g} "
            f"GiB memory limit of a worker of {where}: lower chunk_size"
        )


def run_sweep(
    spec: SweepSpec,
    out: str | Path,
    scheduler: str | None = None,
    n_workers: int | None = None,
    serial: bool = False,
    progress: bool = True,
    client=None,
    engine: str = "auto",
    command: str | None = None,
    scheduler_file: str | os.PathLike | None = None,
    wait_workers: float | None = None,
    security=None,
) -> SweepRun:
    """Evaluate ``spec`` into the dataset folder ``out``, skipping chunks already on disk and verified.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    out : str or path-like
        The dataset folder (created; a folder of the same spec is resumed).
    scheduler : str, optional
        Address of a running Dask scheduler (``tcp://HOST:8786``).
    n_workers : int, optional
        Worker processes of the local cluster (default 2, at most the CPUs this process may use). With
        ``scheduler`` or ``client``: refused if more than the scheduler reports.
    serial : bool, default False
        Compute in this process, without Dask.
    progress : bool, default True
        Show a progress bar (only on a terminal).
    client : distributed.Client, optional
        A client to run on (instead of ``scheduler`` or a local cluster).
    engine : {"auto", "serial", "dask"}, default "auto"
        Without ``scheduler`` or ``client``: ``"serial"`` as ``serial=True``; ``"dask"`` always starts a
        local cluster; ``"auto"`` computes the first chunk in this process (after loading the kernels),
        times it and continues here unless :func:`~regensus.design.sweep.cluster.choose_engine` estimates
        that a local cluster of ``n_workers`` saves more than
        :data:`~regensus.design.sweep.cluster.ENGINE_MARGIN_S` with its start-up
        (:data:`~regensus.design.sweep.cluster.CLUSTER_STARTUP_S`) counted; one chunk to compute always
        runs here. The choice and its estimates are :attr:`SweepRun.engine` and
        :attr:`SweepRun.engine_reason`.
    command : str, optional
        The command line of this run, recorded in the manifest with each chunk it computes (the CLI gives
        ``regensus sweep …``). Default: a description of the call, ``run_sweep(spec, out='…', serial=True) from
        SCRIPT``. :attr:`SweepRun.chunk_commands` lists the commands that computed the dataset's chunks.
    scheduler_file : str or path-like, optional
        The scheduler file a running scheduler wrote (``dask scheduler --scheduler-file PATH``,
        ``dask-jobqueue``/``dask-mpi`` on a shared file system): its address is used as ``scheduler``.
    wait_workers : float, optional
        With ``scheduler``, ``scheduler_file`` or ``client``: seconds to wait for the cluster's workers to join
        (one, or ``n_workers`` if given) before refusing; default :data:`WORKER_WAIT_S`. A batch-queue or
        Kubernetes cluster starts with none: give the time its first worker needs to start.
    security : distributed.Security, optional
        TLS settings for a ``tls://`` scheduler (the CLI's ``--tls-ca-file/--tls-cert/--tls-key``); without it a
        ``tls://`` address needs dask's config ``distributed.comm.tls.ca-file``, ``…client.cert`` and ``…client.key``.

    Returns
    -------
    SweepRun
        What this run did.

    Raises
    ------
    SettingsError
        Arguments of the wrong type; a sweep beyond the caps (designs, chunks, memory per process);
        more local workers than CPUs; an unreachable scheduler or one without workers; a folder that
        holds a different sweep or is in use by another run (``sweep.lock``).
    InputFileError
        A damaged or edited manifest.
    OutputError
        An output folder that cannot be written, too little disk space, a write that failed (disk full).

    Notes
    -----
    Chunks found on disk but unusable (hash mismatch, file missing, not recorded) are recomputed, each
    announced on stderr as ``note: chunk 5: hash mismatch, recomputing``.

    The plausibility warnings a chunk raises travel back with it from the worker and are raised in this process
    (a :class:`~regensus.errors.PlausibilityWarning` each, once), in chunk order: a run on a cluster gives the
    serial run's list (:attr:`SweepRun.chunk_warnings`).
    """
    from regensus.files import output_folder

    check_arguments(spec, out, scheduler, n_workers, serial, progress, client, engine, command)
    check_cluster_arguments(scheduler, scheduler_file, wait_workers, security, serial, client, engine)
    remote = {"security": security, "wait_s": wait_workers, "what": "--scheduler"}
    if scheduler_file is not None:
        scheduler = scheduler_address(scheduler_file)
        remote["what"] = f"the address in --scheduler-file '{str(scheduler_file)[:200]}'"
    if scheduler:  # a bad address or TLS setting: refused before the output folder is made
        check_address(scheduler, security, remote["what"])
    locked = functools.partial(locked_run, remote=remote)  # the connection's settings, for on_dask
    if command is None:
        command = describe_call(out, scheduler, n_workers, serial, client, engine)
    serial = serial or engine == "serial"
    spec.validate_all()
    notes: list[str] = []

    def note(text: str) -> None:
        notes.append(text)
        print(f"note: {text}", file=sys.stderr, flush=True)

    local = not serial and client is None and not scheduler
    cpus = available_cpus()
    if local and n_workers is not None and n_workers > cpus:
        raise SettingsError(
            f"{n_workers} local workers requested, but this machine gives this process {cpus} CPUs: use --workers "
            f"{cpus} or fewer (each worker is a single-threaded process), or --scheduler for a larger cluster"
        )
    workers = (n_workers or min(2, cpus)) if local else None
    _require_sweep_memory(spec, 1 if serial else (workers or 0))
    fresh = not Path(out).exists()
    out = output_folder(out, "sweep output folder").resolve()
    output_folder(out / "data", "sweep data folder")
    run_id = new_run_id()
    acquire_lock(out, run_id, note)
    refused = False
    try:
        return locked(
            spec, out, run_id, scheduler, workers, n_workers, serial, progress, client, note, notes, engine, command
        )
    except (SettingsError, ParameterError):
        refused = True  # a design the analysis refuses (an undamped mode, a grid too coarse): bad input
        raise
    finally:
        with contextlib.suppress(OSError):
            remove_temps(out, run_id)
        release_lock(out, run_id)
        if refused and fresh:  # the folder this run created holds nothing of a sweep it refused
            import shutil

            shutil.rmtree(out, ignore_errors=True)


def _require_sweep_memory(spec, processes: int) -> None:
    """Refuse (SettingsError) a sweep whose ``processes`` (this one when serial, else the local workers; 0: a
    remote cluster, not checked here) would each hold more than this machine can give: a chunk of designs, the
    whole Latin-hypercube sample with ``method = 'lhs'``, a time-domain run's steps."""
    from regensus.checks import require_memory

    if processes:
        require_memory(
            processes * process_memory_bytes(spec),
            f"the sweep ({processes} process{'es' if processes > 1 else ''} holding a chunk of "
            f"{min(spec.effective_chunk_size, spec.n_designs)} designs"
            f"{' and the whole Latin-hypercube sample' if spec.design.method == 'lhs' else ''} each)",
            "lower chunk_size, --workers or n_samples"
            + (", or use method = 'sobol' (generated chunk by chunk)" if spec.design.method == "lhs" else "")
            # a time-domain run holds its steps whatever the chunk: 1e9 Hz x 2 s asked 745 GiB for "chunk_size"
            + (
                f", or time_domain.duration_s x sample_rate_hz ({spec.time_domain.duration_s:g} s x "
                f"{spec.time_domain.sample_rate_hz:g} Hz per run)"
                if spec.analysis == "time_domain"
                else ""
            ),
        )


def locked_run(
    spec,
    out,
    run_id,
    scheduler,
    workers,
    n_workers,
    serial,
    progress,
    client,
    note,
    notes,
    engine="auto",
    command=None,
    remote=None,
) -> SweepRun:
    """The part of :func:`run_sweep` that runs holding the folder's lock."""
    manifest, todo, bad = _chunks_to_compute(spec, out, run_id, note)
    n_chunks = spec.n_chunks
    per_design = spec.harmonic.frequencies().size if spec.analysis == "harmonic" else 1
    # the chunk size travels resolved, so a worker never re-derives it from its own defaults
    spec_json = json.dumps({**spec.model_dump(mode="json"), "chunk_size": spec.effective_chunk_size})
    show = progress and sys.stderr.isatty()
    committer = Committer(out, manifest, run_id, command)
    t0 = time.perf_counter()
    clock = {"startup": 0.0}  # start-up so far (kernels loaded here, cluster started) [s]
    designs = failed = 0
    label = "serial"
    warned = _InChunkOrder(todo)

    ok = False
    try:
        with progress_bar(n_chunks, n_chunks - len(todo), show) as bar:
            task = bar.add_task("sweep", total=n_chunks, completed=n_chunks - len(todo), rate="")

            def finished(chunk: ChunkFile) -> None:
                nonlocal designs, failed
                committer.add(chunk)
                warned.release(chunk)
                failed += chunk.failed
                designs += spec.chunk_length(chunk.index)
                dt = time.perf_counter() - t0 - clock["startup"]  # as SweepRun.designs_per_s
                bar.update(task, advance=1, rate=f"{designs / max(dt, 1e-9):,.0f} designs/s")

            rest = todo
            given = _given_engine(len(todo), n_chunks, serial, client, scheduler, engine, workers)
            if given is not None:
                kind, reason = given
            else:  # time the first chunk here, kernels loaded first, then decide for the others
                tw = time.perf_counter()
                warm_process(spec.analysis)
                tc = time.perf_counter()
                clock["startup"] += tc - tw
                finished(run_chunk_task(spec_json, todo[0], str(out), run_id))
                first_s = time.perf_counter() - tc
                per_chunk = first_s * spec.effective_chunk_size / spec.chunk_length(todo[0])
                rest = todo[1:]
                kind, reason = choose_engine(len(rest), per_chunk, CLUSTER_STARTUP_S, workers)
                reason = f"auto: first chunk {first_s:.3g} s here; {reason}"
            if kind == "serial":
                for i in rest:
                    finished(run_chunk_task(spec_json, i, str(out), run_id))
            else:
                label = on_dask(
                    spec, out, run_id, spec_json, rest, scheduler, workers, n_workers, client, finished, clock, remote
                )
            committer.flush()
        ok = True
    finally:
        if not ok:  # keep what was finished (Ctrl-C, a failed chunk), unless recording itself failed
            with contextlib.suppress(RegensusError, OSError):
                committer.flush()
    elapsed = time.perf_counter() - t0
    _close_run(manifest, out, run_id, n_chunks, failed, designs)
    return SweepRun(
        str(out),
        spec.n_designs,
        n_chunks,
        committer.committed,
        n_chunks - len(todo),
        elapsed,
        clock["startup"],
        designs,
        designs * per_design,
        label,
        len(bad),
        tuple(notes),
        kind,
        reason,
        command or "",
        tuple(chunk_commands(manifest)),
        failed,
        tuple(warned.raised),
    )


def _close_run(manifest: dict, out: Path, run_id: str, n_chunks: int, failed: int, designs: int) -> None:
    """After the chunks: one warning for the designs that failed their own check, and the manifest marked
    complete once it holds every chunk."""
    if failed:
        plausibility(
            f"{failed} of the {designs} designs this run computed failed their own check: their outputs are NaN, "
            "the reason in the column check_error (e.g. a run too short for its averaging window: raise duration_s)"
        )
    if len(manifest["chunks"]) == n_chunks and not manifest["complete"]:
        manifest["complete"] = True
        write_json_atomic(out / MANIFEST, manifest, run_id)


def _chunks_to_compute(spec, out: Path, run_id: str, note) -> tuple[dict, list[int], dict[int, str]]:
    """The folder's manifest, the chunks still to compute and the unusable ones found (index: why).

    Each unusable chunk (hash mismatch, file missing, not recorded) is announced with ``note``, dropped from the
    manifest and its file removed; the manifest is marked incomplete then. Refuses (OutputError) a disk with too
    little space for the chunks to compute.
    """
    manifest = prepare_output(spec, out)
    remove_temps(out)  # other runs' temporary files: stale, since this run holds the lock
    problems = verify_chunks(spec, out, manifest)
    bad = {i: why for i, why in problems.items() if why != "not computed yet"}
    for i, why in bad.items():
        note(f"chunk {i}: {why}, recomputing")
        manifest["chunks"].pop(str(i), None)
        with contextlib.suppress(FileNotFoundError):
            chunk_path(out, i).unlink()
    if bad or (problems and manifest["complete"]):
        manifest["complete"] = False
        write_json_atomic(out / MANIFEST, manifest, run_id)
    todo = sorted(problems)
    need, free = dataset_bytes(spec, len(todo)), free_bytes(out / "data")
    if need > free:
        raise OutputError(
            f"the sweep needs about {need / 1e9:.3g} GB more on disk in '{out}', which has {free / 1e9:.3g} GB free: "
            "free space or choose another --output"
        )
    return manifest, todo, bad


def _given_engine(
    n_todo: int, n_chunks: int, serial, client, scheduler, engine: str, workers
) -> tuple[str, str] | None:
    """The engine (``serial``, ``scheduler`` or ``local-cluster``) and its reason when the arguments or the
    number of chunks to compute decide it; None when ``auto`` times the first chunk here to decide."""
    if not n_todo:
        return "serial", f"nothing to compute: all {n_chunks} chunks are on disk and verified"
    if serial:
        return "serial", "serial requested (--serial)"
    if client is not None:
        return "scheduler", "a Dask client was given"
    if scheduler:
        return "scheduler", "a Dask scheduler was given (--scheduler)"
    if engine == "dask":
        return "local-cluster", "a local Dask cluster was requested (--engine dask)"
    if n_todo < 2 or (workers or 1) < 2:
        kind, reason = choose_engine(n_todo, 0.0, CLUSTER_STARTUP_S, workers or 1)
        return kind, f"auto: {reason}"
    return None


class _InChunkOrder:
    """Raises each chunk's plausibility warnings once its predecessors' are: chunk order, whatever the engine
    (Dask finishes chunks out of order); each text once. :attr:`raised` lists them in that order."""

    def __init__(self, todo: list[int]) -> None:
        self.raised: list[str] = []  # the chunks' warnings, each once
        self._seen: set[str] = set()  # the same, for a membership test in O(1) (a design's values are in its text)
        self._held: dict[int, tuple[str, ...]] = {}  # warnings of chunks finished before an earlier one (Dask)
        self._order = iter(todo)
        self._due = next(self._order, None)  # the chunk whose warnings are raised next

    def release(self, chunk: ChunkFile) -> None:
        """Hold ``chunk``'s warnings; raise every held chunk's that is now due."""
        self._held[chunk.index] = chunk.warnings
        while self._due is not None and self._due in self._held:
            for text in self._held.pop(self._due):
                if text not in self._seen:
                    self._seen.add(text)
                    self.raised.append(text)
                    plausibility(text)  # as the chunk raised it (a design's values are in its text)
            self._due = next(self._order, None)


def on_dask(spec, out, run_id, spec_json, todo, scheduler, workers, n_workers, client, finished, clock, remote=None):
    """Compute the chunks ``todo`` on Dask, calling ``finished(chunk)`` for each as it completes.
    Adds the start-up (connecting or starting the cluster, loading the kernels on its workers) to
    ``clock["startup"]`` [s]; returns the scheduler's label. ``remote``: ``security``, ``wait_s`` and ``what``
    (the option that named the scheduler) for a scheduler or client."""
    remote = remote or {}
    t_start = time.perf_counter()
    from distributed import Client, as_completed

    own_cluster = own_client = None
    try:
        if client is None:
            if scheduler:
                client = own_client = connect(scheduler, remote.get("security"), remote.get("what", "--scheduler"))
                label = where = scheduler
            else:
                own_cluster = local_cluster(workers)
                client = Client(own_cluster)
                label = f"local cluster ({workers} workers)"
                where = "the local cluster"
        else:
            label, where = "dask client", "the client's cluster"
        if own_cluster is None:
            check_cluster(client, where, n_workers, spec, remote.get("wait_s"))
        warm_workers(client, spec.analysis)
        clock["startup"] += time.perf_counter() - t_start
        futs = [
            client.submit(
                run_chunk_task,
                spec_json,
                i,
                str(out),
                run_id,
                key=f"regensus-{spec.spec_hash[:10]}-{run_id}-{i}",  # the run id: never an earlier run's result
                pure=False,
                retries=2,
            )
            for i in todo
        ]
        for batch in as_completed(futs, with_results=True).batches():
            for fut, chunk in batch:
                if not isinstance(chunk, ChunkFile):  # cancelled by the scheduler (e.g. restarted)
                    raise SettingsError(f"a chunk task was cancelled by the Dask scheduler at {where}: rerun to resume")
                finished(chunk)
                fut.release()
        return label
    finally:
        if own_cluster is not None:
            client.close()
            own_cluster.close()
        elif own_client is not None:
            own_client.close()
