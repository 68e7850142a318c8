"""OpenCRG road surfaces as two-track profiles, through the optional extra ``regensus[crg]`` (theory §9.2).

An OpenCRG file (ASAM OpenCRG, ``.crg``: the binary ``KRBI``/``KDBI`` and text ``LRFI``/``LDFI``
formats) describes a road surface as an elevation grid along a reference line: cross sections at
``u`` [m] along the line, long sections at ``v`` [m] across it (positive to the left).
:func:`read_crg` loads one with `pycrg <https://pypi.org/project/pycrg/>`_, the Python bindings
of ASAM's OpenCRG C library (loader, modifiers and evaluation of the reference implementation),
and samples the surface under the left and right wheels, ``v = ±w/2`` for a track width ``w``,
at every cross section: a :class:`~regensus.roads.two_track.TwoTrackProfile`.

The elevation is OpenCRG's evaluated surface ``z(u, v)`` (the grid, interpolated bilinearly, plus
the reference line's elevation, slope and banking, after the file's modifiers; a file without a
``$ROAD_CRG_MODS`` section gets OpenCRG's default modifiers). pycrg is an optional dependency:
``pip install "regensus[crg]"``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from regensus.errors import InputFileError, SettingsError
from regensus.roads.checks import check_number
from regensus.roads.two_track import TwoTrackProfile

#: the extra that brings the reader
CRG_EXTRA = "regensus[crg]"


def _pycrg():
    try:
        import pycrg
    except ImportError:
        raise SettingsError(
            f'reading OpenCRG files needs the optional extra: pip install "{CRG_EXTRA}" (the pycrg package)'
        ) from None
    return pycrg


def read_crg(path: str | Path, speed: float, track_width_m: float) -> TwoTrackProfile:
    """Load an OpenCRG file as the left and right wheel tracks along its reference line.

    Parameters
    ----------
    path : str or Path
        The ``.crg`` file.
    speed : float
        Speed ``u`` [m/s], > 0, at which the profile is crossed.
    track_width_m : float
        Distance between the left and right wheels [m], > 0 (e.g. a vehicle's ``w_f``): the tracks are the
        long lines ``v = +w/2`` (left) and ``v = −w/2`` (right) of the reference line.

    Returns
    -------
    TwoTrackProfile
        ``distance`` the cross sections' ``u`` [m] (along the reference line), ``left`` and ``right`` the
        surface elevation ``z(u, ±w/2)`` [m]; ``source`` names the file.

    Raises
    ------
    SettingsError
        When the extra is missing (``pip install "regensus[crg]"``), for a speed or track width that is not
        > 0, and for tracks outside the file's lateral range.
    InputFileError
        For a file that does not exist, cannot be read, is not an OpenCRG file that OpenCRG's loader
        accepts, or has no finite elevation along a track.

    References
    ----------
    .. [1] ASAM OpenCRG 1.2 (file format and reference C library).
    .. [2] regensus theory manual, docs/theory.md §9.2 (two-track roads).
    """
    pycrg = _pycrg()
    speed = check_number("profile speed", speed, lo=0.0, strict=True, unit="m/s")
    w = check_number("track width", track_width_m, lo=0.0, strict=True, unit="m")
    p = Path(path)
    what = f"OpenCRG file '{p}'"
    if not p.is_file():
        raise InputFileError(
            f"{what} {'is a folder' if p.is_dir() else 'does not exist'}: give the path of a .crg file"
        )
    level = pycrg.get_message_level()
    pycrg.set_message_level(pycrg.MSG_LEVEL_NONE)  # OpenCRG's own messages would quote the file's lines
    try:
        try:
            ds = pycrg.DataSet.open(str(p))
        except pycrg.OpenCRGError:
            raise InputFileError(
                f"{what} is not an OpenCRG file that OpenCRG's loader accepts (header, data definition or data "
                'records); check it with "pycrg-show"'
            ) from None
        except OSError as exc:
            raise InputFileError(f"{what} cannot be read: {exc.strerror or type(exc).__name__}") from None
        with ds:
            v_lo, v_hi = ds.v_range()
            if not (v_lo <= -0.5 * w and 0.5 * w <= v_hi):
                raise SettingsError(
                    f"track width {w:g} m does not fit the road of {what}: its long sections span v = {v_lo:g} … "
                    f"{v_hi:g} m from the reference line; give a track width up to {2 * min(-v_lo, v_hi):.4g} m"
                )
            u = np.asarray(ds.grid().u, float)
            cp = ds.create_contact_point()
            left = np.asarray(cp.uv_to_z_many(u, np.full(u.shape, 0.5 * w)), float)
            right = np.asarray(cp.uv_to_z_many(u, np.full(u.shape, -0.5 * w)), float)
    finally:
        pycrg.set_message_level(level)
    for side, z in (("left", left), ("right", right)):
        bad = np.flatnonzero(~np.isfinite(z))
        if bad.size:
            raise InputFileError(
                f"{what}: no finite elevation on the {side} track (v = {'+' if side == 'left' else '−'}{0.5 * w:g} m) "
                f"at u = {u[bad[0]]:g} m (a missing grid value there or next to it); fill the grid or set the "
                "GRID_NAN_MODE modifier"
            )
    return TwoTrackProfile(u, left, right, speed, source=str(p))


__all__ = ["CRG_EXTRA", "read_crg"]
