"""Tabular force–velocity maps of a passive damper, read from CSV (theory §10.1).

A map is a CSV file with the header ``velocity_m_s,force_n`` and one row per point: the stroke velocity
``ṡ`` [m/s] (positive in compression), strictly increasing, and the damper's force on the body [N]. Blank
lines and lines starting with ``#`` are skipped. Between its points the force is piecewise linear; beyond the
table it is extrapolated with the end segments' slopes.

The map must be passive (the force has the sign of the velocity, or is 0) and stay passive when
extrapolated (neither end segment may fall). A passive damper gives no force at rest: a row at
``velocity_m_s = 0`` must have ``force_n = 0``, and without such a row the point ``(0, 0)`` is inserted, so
that no segment crosses ``ṡ = 0``.

Every refusal is one line (:class:`~regensus.errors.InputFileError`) naming the file and the line, never
its contents. A file is read once: later reads of the same unchanged file (path, size, modification time)
return the same :class:`DamperMap`.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from functools import lru_cache

from regensus.errors import InputFileError
from regensus.files import read_numeric_csv

#: the CSV header of a map (column names, in order)
MAP_COLUMNS = ("velocity_m_s", "force_n")
#: largest map file read [bytes] (a map has tens of rows; 1 MB is ~40 000)
MAX_MAP_BYTES = 1_000_000
#: most points of a map (after the point (0, 0) is inserted)
MAX_MAP_POINTS = 10_000
#: largest |velocity| of a map point [m/s] (beyond any stroke velocity on a road, as the blow-off bound)
MAX_MAP_VELOCITY_M_S = 100.0
#: largest |force| of a map point [N] (1e8 N·s/m, the parameters' damping bound, at 10 m/s)
MAX_MAP_FORCE_N = 1e9
#: steepest segment of a map [N·s/m]: the bound of a damping coefficient such as ``c_s``
MAX_MAP_SLOPE_NS_M = 1e8


@dataclass(frozen=True)
class DamperMap:
    """A passive damper's piecewise-linear force–velocity map (theory §10.1).

    ``velocity`` [m/s] strictly increasing, ``force`` [N], with the point (0, 0) among them. Segment ``i`` runs
    from point ``i`` to ``i + 1``; below the first point the first segment is extended, above the last the last.
    """

    path: str
    velocity: tuple[float, ...]
    force: tuple[float, ...]

    @property
    def velocity_range(self) -> tuple[float, float]:
        """Lowest and highest velocity of the table [m/s]."""
        return self.velocity[0], self.velocity[-1]

    def segments(self) -> tuple[list[float], list[float], list[float]]:
        """Each segment's anchor velocity [m/s], anchor force [N] and slope [N·s/m]: ``F = F_a + k (ṡ − v_a)``.

        The anchor is the segment's end nearer ``ṡ = 0`` (for the segments next to 0 the point (0, 0), so that a
        map of two points per side, ``(±V, c V)`` with ``V`` a power of 2, gives ``c ṡ`` exactly)."""
        va, fa, k = [], [], []
        v, f = self.velocity, self.force
        for i in range(len(v) - 1):
            j = i if v[i] >= 0.0 else i + 1
            va.append(v[j])
            fa.append(f[j])
            k.append((f[i + 1] - f[i]) / (v[i + 1] - v[i]))
        return va, fa, k

    def force_at(self, velocity: float) -> float:
        """The map's force [N] at a stroke velocity [m/s] (the kernel's law, in Python)."""
        va, fa, k = self.segments()
        i = 0
        while i < len(va) - 1 and velocity >= self.velocity[i + 1]:
            i += 1
        return fa[i] + k[i] * (velocity - va[i])


def read_damper_map(path: str) -> DamperMap:
    """Read and check a damper map (see the module docstring).

    Parameters
    ----------
    path : str
        CSV file, relative to the working directory or absolute.

    Returns
    -------
    DamperMap

    Raises
    ------
    InputFileError
        In one line, for a file that is missing, unreadable, not UTF-8, larger than :data:`MAX_MAP_BYTES`, with a
        wrong header, a malformed or non-finite row, velocities not strictly increasing, a force of the wrong
        sign (active), a force at rest, or an end segment whose extrapolation would turn active.
    """
    if not isinstance(path, str):
        raise InputFileError(f"damper_map must be the path of a CSV file, got {type(path).__name__}")
    if not path.strip():
        raise InputFileError("damper_map is empty: give the path of a CSV file (columns velocity_m_s, force_n)")
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise InputFileError(f"damper_map '{path}' does not exist: give the path of a CSV file") from None
    except OSError as e:
        raise InputFileError(f"cannot read damper_map '{path}': {e.strerror or 'unreadable'}") from None
    if not os.path.isfile(path):
        raise InputFileError(f"damper_map '{path}' is not a file: give the path of a CSV file")
    if st.st_size > MAX_MAP_BYTES:
        raise InputFileError(
            f"damper_map '{path}' has {st.st_size} bytes, more than {MAX_MAP_BYTES}: a map needs a few rows"
        )
    return _read(os.path.abspath(path), st.st_mtime_ns, st.st_size, path)


@lru_cache(maxsize=64)
def _read(abspath: str, mtime_ns: int, size: int, path: str) -> DamperMap:
    del mtime_ns, size  # the cache key: a changed file is read again
    what = f"damper_map '{path}'"
    # the package's one numeric CSV reader: UTF-8 with or without a byte-order mark, the header required
    table = read_numeric_csv(
        path, "damper_map", (2,), "stroke velocity [m/s], force [N]", MAX_MAP_BYTES, min_rows=1, header=MAP_COLUMNS
    )
    if table.data.shape[0] > MAX_MAP_POINTS:
        raise InputFileError(f"{what} has more than {MAX_MAP_POINTS} rows")
    rows: list[tuple[int, float, float]] = []
    for n, (v, f) in zip(table.lines, table.data.tolist()):
        if not (math.isfinite(v) and math.isfinite(f)):
            raise InputFileError(f"{what}, line {n}: velocity and force must be finite (no NaN or inf)")
        if abs(v) > MAX_MAP_VELOCITY_M_S or abs(f) > MAX_MAP_FORCE_N:
            raise InputFileError(
                f"{what}, line {n}: |velocity| must be <= {MAX_MAP_VELOCITY_M_S:g} m/s and |force| <= "
                f"{MAX_MAP_FORCE_N:g} N"
            )
        if f * v < 0.0:
            raise InputFileError(
                f"{what}, line {n}: the force has the opposite sign of the velocity; a passive damper only brakes "
                "(force with the sign of the velocity, positive in compression)"
            )
        if v == 0.0 and f != 0.0:
            raise InputFileError(
                f"{what}, line {n}: the force at 0 m/s must be 0 (a passive damper gives no force at rest)"
            )
        if rows and not v > rows[-1][1]:
            raise InputFileError(f"{what}, line {n}: velocity_m_s must be strictly increasing")
        rows.append((n, v, f))
    vel = [v for _, v, _ in rows]
    frc = [f for _, _, f in rows]
    if 0.0 not in vel:  # a passive damper gives no force at rest: the point (0, 0) is inserted
        i = sum(1 for v in vel if v < 0.0)
        vel.insert(i, 0.0)
        frc.insert(i, 0.0)
    if len(vel) < 2:
        raise InputFileError(f"{what} has only the point (0, 0): give at least one point at a velocity other than 0")
    if (frc[1] - frc[0]) < 0.0 or (frc[-1] - frc[-2]) < 0.0:
        end = "first" if (frc[1] - frc[0]) < 0.0 else "last"
        raise InputFileError(
            f"{what}: the force falls along the {end} segment, so the map extrapolated beyond its table would turn "
            "active (change sign): add a point beyond it whose force does not fall"
        )
    steepest = max(abs(frc[i + 1] - frc[i]) / (vel[i + 1] - vel[i]) for i in range(len(vel) - 1))
    if steepest > MAX_MAP_SLOPE_NS_M:
        raise InputFileError(
            f"{what}: a segment rises at {steepest:.3g} N·s/m, above {MAX_MAP_SLOPE_NS_M:g} N·s/m (the bound of c_s): "
            "space its velocities further apart"
        )
    return DamperMap(path, tuple(vel), tuple(frc))
