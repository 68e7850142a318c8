"""Design sweeps at scale: chunked, on Dask, into a resumable Parquet dataset (theory §5).

A sweep file (TOML, see ``examples/sweep_harmonic.toml``) names a preset,
fixed overrides, a design (a full grid, or ``n_samples`` Latin-hypercube or
scrambled Sobol' points over ranges of any canonical parameters) and one
analysis: ``harmonic`` (theory §4, designs × frequencies through the compiled
harmonic kernel), ``random_road`` (ISO 8608 spectral integration, theory §2),
``time_domain`` (:func:`regensus.mechanics.time_domain`, one run per design) or ``harvester`` (one averaged
run of the harvesting chain per design, :mod:`~regensus.design.sweep.harvester`, theory §10).

The designs are cut into chunks of ``chunk_size``. Chunk i's table is a pure
function of (spec, i): the design values are the grid points, or rows of the
seeded sample, with global index ``design``. Each finished chunk is written
under a temporary name unique to the run, recorded in ``manifest.json`` (its
row count, size and SHA-256), and only then renamed to
``data/chunk-<i>.parquet`` (``os.replace``). ``manifest.json`` also records
the spec, its hash (which also covers the resolved preset values), the design
and chunk counts and the column names, each checked against the others. A
rerun of the same spec into the same folder verifies every recorded chunk,
recomputes the missing or damaged ones (saying so on stderr) and never rewrites
a good one; a different spec refuses the folder, and so does a folder whose
lock file ``sweep.lock`` belongs to a run still going. :func:`load_sweep`
verifies every chunk and refuses a damaged one. Up-front caps:
:data:`~regensus.design.sweep.spec.MAX_DESIGNS` designs,
:data:`~regensus.design.sweep.spec.MAX_CHUNKS` chunks, the memory a process
holds (:func:`regensus.checks.require_memory`), the disk space, and no more
local workers than CPUs.

The parts: :mod:`~regensus.design.sweep.spec` (the file's schema),
:mod:`~regensus.design.sweep.chunks` (what a chunk holds),
:mod:`~regensus.design.sweep.store` (manifest and Parquet files),
:mod:`~regensus.design.sweep.cluster` (the local Dask cluster),
:mod:`~regensus.design.sweep.harvester` (the harvester analysis) and
:mod:`~regensus.design.sweep.runner` (:func:`run_sweep`).
"""

from regensus.design.sweep.chunks import chunk_columns, chunk_designs, chunk_memory_bytes, dataset_bytes
from regensus.design.sweep.cluster import (
    LEAN_LOCAL_CLUSTER,
    local_cluster,
    warm_workers,
)
from regensus.design.sweep.runner import SweepRun, run_chunk_task, run_sweep
from regensus.design.sweep.spec import (
    HARMONIC_OUTPUTS,
    MAX_CHUNKS,
    MAX_DESIGNS,
    TIME_DOMAIN_OUTPUTS,
    SweepSpec,
)
from regensus.design.sweep.store import (
    chunk_path,
    load_sweep,
    missing_chunks,
    prepare_output,
)

__all__ = [
    "chunk_columns",
    "chunk_designs",
    "chunk_memory_bytes",
    "dataset_bytes",
    "LEAN_LOCAL_CLUSTER",
    "local_cluster",
    "warm_workers",
    "SweepRun",
    "run_chunk_task",
    "run_sweep",
    "HARMONIC_OUTPUTS",
    "MAX_CHUNKS",
    "MAX_DESIGNS",
    "TIME_DOMAIN_OUTPUTS",
    "SweepSpec",
    "chunk_path",
    "load_sweep",
    "missing_chunks",
    "prepare_output",
]
