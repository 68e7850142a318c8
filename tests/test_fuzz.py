"""Fuzz suite: every answer is either right or an explicit refusal.

Each property draws inputs within, near and far beyond physical ranges (log-uniform
magnitudes 1e-300..1e300, zero, negative, NaN, inf) and of the wrong type (bools,
strings, None, containers), and asserts that the call either

* raises a :class:`regensus.errors.RegensusError` subclass whose message is one
  non-empty line without a traceback (a clean refusal), or
* returns finite numbers that pass the result's own oracle: the energy ledger of the
  linear simulation closes within the model's stated bound (a conservation law),
  efficiencies lie in [0, 1] and mean powers into dampers are >= 0 (passivity),
  damping ratios lie in [0, 1] (a passive system's eigenvalues are in the closed
  left half-plane), and a damper loop's equivalent damping equals its ``c``
  (closed form of theory §3.5).

Any other exception (TypeError, ZeroDivisionError, OverflowError, MemoryError, a
ValueError that is not a RegensusError, …) fails the property. The CLI properties
run random argument lists through typer's CliRunner: exit 0 with parseable JSON and
no null or non-finite number, or exit 2/3 with exactly one ``error:`` line.

Every failure category the suite has found is kept as an explicit ``@example`` (marked
``found:``), run first on every run, so that a fixed category stays fixed.

The CI run is bounded and deterministic (derandomized, no example database);
``REGENSUS_FUZZ_EXAMPLES=1000 .venv/bin/python -m pytest tests/test_fuzz.py`` is a
longer, randomized run (``make fuzz``). Add ``--hypothesis-show-statistics`` to see
how many examples were refused and answered per property.
"""

from __future__ import annotations

import atexit
import dataclasses
import functools
import json
import math
import os
import shutil
import tempfile
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, Phase, event, example, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from cli_helpers import run_main
from regensus.errors import PlausibilityWarning, RegensusError
from regensus.parameters.electrical import electrical_names
from regensus.parameters.suspension import parameter_names

# ----------------------------------------------------------------------------- settings
DEFAULT_EXAMPLES = 25
N_EXAMPLES = int(os.environ.get("REGENSUS_FUZZ_EXAMPLES", str(DEFAULT_EXAMPLES)))
FUZZ = settings(
    max_examples=N_EXAMPLES,
    deadline=None,
    derandomize=N_EXAMPLES <= DEFAULT_EXAMPLES,  # CI: the same examples every run
    database=None,  # never write .hypothesis/ (the tree stays clean)
    suppress_health_check=list(HealthCheck),
    phases=(Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink),  # no "explain": it traces, slowly
    print_blob=True,
)
#: `regensus response` saves two figures per run (~2.5 s): fewer examples of it
FUZZ_SLOW = settings(FUZZ, max_examples=max(3, N_EXAMPLES // 5))

#: fraction tolerance of efficiencies and damping ratios (rounding of a ratio of sums)
FRACTION_TOL = 1e-9

# ----------------------------------------------------------------------------- model names
PRESETS = ("li2019_car", "li2019_car_passive", "li2019_rig", "wang_hybrid")


def _nominals() -> tuple[dict[str, float], dict[str, object]]:
    """Typical magnitude of every parameter, from the presets (1 where no preset sets a non-zero number)."""
    from regensus.parameters.presets import load_preset

    susp: dict[str, float] = {}
    for name in PRESETS:
        for k, v in load_preset(name).parameters.values().items():
            if isinstance(v, (int, float)) and not isinstance(v, bool) and v != 0 and k not in susp:
                susp[k] = float(v)
    rig = load_preset("li2019_rig").electrical
    assert rig is not None, "li2019_rig has an electrical chain"
    return susp, dict(rig.model_dump())


SUSP_NOMINAL, ELEC_NOMINAL = _nominals()
SUSP_NAMES = sorted(parameter_names())
ELEC_NAMES = sorted(electrical_names())
OUTPUT_NAMES = ("body_acceleration", "tire_deflection", "suspension_stroke", "tire_load", "damper_force")


from regensus.harvesting.guards import AVERAGED_LEDGER_BOUND, SWITCHED_LEDGER_BOUND  # noqa: E402
from regensus.mechanics.time_domain import LEDGER_RESIDUAL_BOUND  # noqa: E402

#: the energy-ledger bounds the models state (imported, so that a rename fails here instead of switching a check off)
LINEAR_RESIDUAL_BOUND = LEDGER_RESIDUAL_BOUND
CHAIN_RESIDUAL_BOUND = {"switched": SWITCHED_LEDGER_BOUND, "averaged": AVERAGED_LEDGER_BOUND}


#: scratch folder of the suite, outside the tree and removed at exit: a road profile, response outputs
SCRATCH = Path(tempfile.mkdtemp(prefix="regensus-fuzz-"))
atexit.register(shutil.rmtree, SCRATCH, ignore_errors=True)


def _write_profile() -> str:
    """A small valid road profile: 0-50 m, a 5 cm bump at 10 m (distance [m], height [m])."""
    d = np.linspace(0.0, 50.0, 501)
    h = np.where(np.abs(d - 10.0) < 0.5, 0.05, 0.0)
    p = SCRATCH / "road.csv"
    p.write_text("distance_m,height_m\n" + "\n".join(f"{a},{b}" for a, b in zip(d, h)))
    return str(p)


CSV_ROAD = _write_profile()


# ----------------------------------------------------------------------------- value strategies
SPECIAL_FLOATS = (
    0.0,
    -0.0,
    math.nan,
    math.inf,
    -math.inf,
    5e-324,  # smallest subnormal
    2.2250738585072014e-308,  # smallest normal
    1.7976931348623157e308,  # largest float
    -1.0,
)
JUNK: tuple[object, ...] = (True, False, None, "abc", "", "1e3", "nan", [1.0], (), {}, 1j, b"1")


def mix(*strategies: st.SearchStrategy) -> st.SearchStrategy:
    """One of ``strategies``, a strategy given k times being k times as likely (``st.one_of`` drops repeats)."""
    return st.sampled_from(strategies).flatmap(lambda s: s)


@functools.cache
def physical(nominal: float = 1.0) -> st.SearchStrategy[float]:
    """Floats within a decade of ``nominal`` (log-uniform), the sign of ``nominal``."""
    nominal = float(nominal) or 1.0
    return st.floats(-1, 1).map(lambda e: nominal * 10.0**e)


@functools.cache
def number(nominal: float = 1.0) -> st.SearchStrategy[float]:
    """Floats around ``nominal`` (one decade; 4 parts in 8), near it (six decades), far (1e-300..1e300,
    either sign), special (0, -0, NaN, ±inf, subnormal, largest) and ``-nominal``."""
    nominal = float(nominal) or 1.0
    phys = physical(nominal)
    return mix(
        phys,
        phys,
        phys,
        phys,
        st.floats(-6, 6).map(lambda e: nominal * 10.0**e),
        st.builds(lambda s, e: s * 10.0**e, st.sampled_from((1.0, -1.0)), st.floats(-300, 300)),
        st.sampled_from(SPECIAL_FLOATS),
        st.just(-nominal),
    )


@functools.cache
def value(nominal: float = 1.0) -> st.SearchStrategy[object]:
    """A number as :func:`number` (5 parts in 6) or a value of the wrong type (bool, str, None, containers)."""
    n = number(nominal)
    return mix(n, n, n, n, n, st.sampled_from(JUNK))


def integer(typical: tuple[int, int]) -> st.SearchStrategy[object]:
    """Integers in the typical range, small and negative, astronomically large, floats and junk."""
    lo, hi = typical
    return mix(
        st.integers(lo, hi),
        st.integers(lo, hi),
        st.integers(-10, max(lo, 0) + 1),
        st.integers(10**12, 10**30),  # refused, or fails at once: never a slow, huge allocation
        number(float(max(hi, 1))),
        st.sampled_from(JUNK),
    )


def override(names: list[str], nominal: dict, extra: dict[str, st.SearchStrategy]) -> st.SearchStrategy[dict]:
    """0-3 parameter overrides by canonical name (now and then an unknown name)."""

    def strat(k: str) -> st.SearchStrategy[object]:
        if k in extra:
            return extra[k]
        v = nominal.get(k, 1.0)
        if isinstance(v, int) and not isinstance(v, bool):
            return integer((max(v // 4, 0), max(v * 4, 4)))
        return value(v if isinstance(v, float) and v else 1.0)

    keys = st.lists(st.sampled_from([*names, "not_a_parameter"]), max_size=3, unique=True)
    keys = mix(st.just([]), keys, keys)
    return keys.flatmap(lambda ks: st.fixed_dictionaries({k: strat(k) for k in ks}))


susp_overrides = override(
    SUSP_NAMES, SUSP_NOMINAL, {"c_t": mix(value(100.0), st.just("law")), "c_t_beta": value(-0.9667)}
)
elec_overrides = override(
    ELEC_NAMES,
    ELEC_NOMINAL,
    {
        "store": st.sampled_from(("battery", "supercap", "Battery", "lead-acid", "", None, 1.0)),
        "f_ctrl": mix(st.none(), value(10e3)),
    },
)
car_spec = st.tuples(st.sampled_from(PRESETS), susp_overrides)


def token(x: object) -> str:
    """A number as the command line would carry it."""
    if isinstance(x, float):
        return repr(x)
    return str(x)


@functools.cache
def num_token(nominal: float = 1.0) -> st.SearchStrategy[str]:
    """A command-line number: :func:`number` written by ``repr`` or ``%g``, or a token that is not a number."""
    n = number(nominal)
    return mix(
        n.map(repr),
        n.map(repr),
        n.map(lambda x: f"{x:g}"),
        n.map(repr),
        st.sampled_from(("abc", "", " ", "1,2", "1e400", "-1e400", "0x10", "1_000", " 5 ", "--json", "nan", "inf")),
    )


def spec(head: str, fields: list[st.SearchStrategy[str]], optional: int = 0) -> st.SearchStrategy[str]:
    """``head:F1:F2…``; the last ``optional`` fields may be left off (or one field too many added)."""
    n_req = len(fields) - optional
    return st.tuples(*fields, st.integers(n_req, len(fields) + 1)).map(
        lambda t: ":".join([head, *list(t[:-1])[: t[-1]], *(["7"] if t[-1] > len(fields) else [])])
    )


ROAD_CLASSES = st.sampled_from(tuple("ABCDEFGH") + ("b", "c", "I", "", "AB", "c ", "1"))


def phys_token(nominal: float) -> st.SearchStrategy[str]:
    return physical(nominal).map(repr)


@functools.cache
def good_road(csv_path: str | None = None) -> st.SearchStrategy[str]:
    """Road strings with physical numbers (each may still be refused, e.g. above the Nyquist frequency)."""
    p = phys_token
    forms = [
        st.tuples(p(2.0), p(0.01)).map(lambda t: f"sine:{t[0]}:{t[1]}"),
        st.tuples(st.sampled_from("ABCDEFGH"), p(16.7), st.integers(0, 9)).map(lambda t: f"iso:{t[0]}:{t[1]}:{t[2]}"),
        st.tuples(p(0.01), p(0.5), p(20.0), p(10.0)).map(lambda t: "chirp:" + ":".join(t)),
        st.tuples(p(0.05), p(0.5), p(10.0)).map(lambda t: "bump:" + ":".join(t)),
        st.tuples(p(0.05), p(0.5), p(10.0), p(0.1)).map(lambda t: "pothole:" + ":".join(t)),
        st.sampled_from(("stepped", "stepped:0.5", "sine:2:0.01", "iso:C:16.667:1")),
    ]
    if csv_path:
        forms.append(p(10.0).map(lambda u: f"csv:{csv_path}:{u}"))
    return mix(*forms)


@functools.cache
def cli_num(nominal: float) -> st.SearchStrategy[str]:
    """An option's number: two parts in three physical, else :func:`num_token`."""
    return mix(phys_token(nominal), phys_token(nominal), num_token(nominal))


@functools.cache
def road_string(csv_path: str | None = None) -> st.SearchStrategy[str]:
    """Road strings of every form ``regensus simulate --help`` lists, with numbers of every kind, and junk:
    half of them with physical numbers (:func:`good_road`)."""
    forms = [
        spec("sine", [num_token(2.0), num_token(0.01), num_token(1.0)], optional=1),
        spec("iso", [ROAD_CLASSES, num_token(16.7), st.sampled_from(("0", "1", "-1", "4294967296", "x", "1.5"))], 1),
        spec(
            "chirp",
            [num_token(0.01), num_token(0.5), num_token(20.0), num_token(10.0)]
            + [st.sampled_from(("linear", "logarithmic", "LOG", "quadratic", ""))],
            optional=1,
        ),
        spec("bump", [num_token(0.05), num_token(0.5), num_token(10.0), num_token(0.1)], optional=1),
        spec("pothole", [num_token(0.05), num_token(0.5), num_token(10.0), num_token(0.1)], optional=1),
        spec("stepped", [num_token(5.0)], optional=1),
        st.sampled_from(("", " ", "sine", "sine:", "foo:1:2", ":::", "SINE:2:0.01", "csv", "csv::1", "\x00")),
    ]
    paths = ["/nonexistent/road.csv", "/", "/dev/null", "/proc/self/status"]
    if csv_path:
        paths += [csv_path, csv_path]
    forms.append(st.tuples(st.sampled_from(paths), num_token(10.0)).map(lambda t: f"csv:{t[0]}:{t[1]}"))
    good = good_road(csv_path)
    return mix(good, good, good, good, good, good, good, good, *forms)


control_string = mix(
    phys_token(1000.0).map(lambda c: f"constant:{c}"),
    phys_token(1000.0).map(lambda c: f"constant:{c}"),
    phys_token(0.4).map(lambda d: f"fixed-duty:{d}"),
    st.just("piecewise:0:800,0.05:1500"),
    spec("constant", [num_token(1000.0)]),
    st.tuples(st.lists(st.tuples(num_token(0.05), num_token(1000.0)), min_size=0, max_size=4)).map(
        lambda t: "piecewise:" + ",".join(f"{a}:{b}" for a, b in t[0])
    ),
    st.just("piecewise:0:800,0.05:1500"),
    spec("fixed-duty", [num_token(0.4)]),
    st.sampled_from(("", "constant", "constant:", "pid:1", "fixed-duty:1", "fixed-duty:-0.1", "piecewise:0")),
)
drive_string = mix(
    phys_token(100.0).map(lambda w: f"constant-speed:{w}"),
    phys_token(100.0).map(lambda w: f"constant-speed:{w}"),
    spec("constant-speed", [num_token(100.0)]),
    st.sampled_from(("", "constant-speed", "constant-speed:", "speed:100", "CONSTANT-SPEED:50")),
)


def log_uniform(lo: float, hi: float) -> st.SearchStrategy[float]:
    """Floats log-uniform in [lo, hi] (hypothesis' own floats crowd near the bounds and small values)."""
    a, b = math.log10(lo), math.log10(hi)
    return st.floats(a, b).map(lambda e: min(max(10.0**e, lo), hi))


@st.composite
def run_length(draw, cap_s: float, typical_rate: float = 1000.0):
    """(duration [s], sample rate [Hz]): a short run (at most ``cap_s`` and 20 000 samples), an invalid one,
    or one astronomically long (must be refused at once); never one that is slow but legitimate."""
    rate = draw(mix(st.floats(50.0, 5000.0), number(typical_rate)))
    kind = draw(st.sampled_from(("short", "short", "short", "invalid", "huge")))
    if kind == "invalid":
        return draw(st.sampled_from((0.0, -1.0, math.nan, math.inf, -math.inf, 5e-324, 1e-300))), rate
    if kind == "huge":
        return draw(st.sampled_from((1e12, 1e20, 1e300, 1.7976931348623157e308))), rate
    dur = draw(log_uniform(1e-3, cap_s))
    if math.isfinite(rate) and rate > 0 and dur * rate > 20_000:
        dur = 20_000 / rate
    return dur, rate


# ----------------------------------------------------------------------------- outcome checks
def check_refusal(err: BaseException) -> None:
    """A clean refusal: a one-line, non-empty message without a traceback."""
    msg = str(err)
    assert msg.strip(), f"{type(err).__name__} with an empty message"
    assert "\n" not in msg and "\r" not in msg, f"{type(err).__name__} message is not one line: {msg!r}"
    assert "Traceback" not in msg, msg


def attempt(run, check) -> None:
    """``check(run())``: a RegensusError, raised by the call or by reading its result (a result may refuse
    lazily, e.g. a summary over a window that is not in steady state), is a clean refusal once its message
    is checked; any other exception, failed assertions of ``check`` included, fails the property.
    PlausibilityWarnings are allowed."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            check(run())
        except RegensusError as e:
            check_refusal(e)
            event(f"refused: {type(e).__name__}")
            return
    if any(issubclass(w.category, PlausibilityWarning) for w in caught):
        event("answered with a PlausibilityWarning")
    event("answered")


def finite(x) -> bool:
    a = np.asarray(x)
    if a.dtype.kind in "biufc":
        return bool(np.all(np.isfinite(a)))
    return True


def assert_fields_finite(obj, what: str, skip: tuple[str, ...] = ()) -> None:
    """Every numeric field of a dataclass result is finite (NaN or inf is a silent wrong answer)."""
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        v = getattr(obj, f.name)
        if isinstance(v, (str, type(None))):
            continue
        if isinstance(v, dict):
            for k, vv in v.items():
                assert finite(vv), f"{what}.{f.name}[{k!r}] = {vv!r} is not finite"
            continue
        if isinstance(v, tuple) and dataclasses.is_dataclass(v):
            continue
        if dataclasses.is_dataclass(v):
            assert_fields_finite(v, f"{what}.{f.name}")
            continue
        assert finite(v), f"{what}.{f.name} is not finite: {np.asarray(v).ravel()[:6]}"


def assert_fraction(name: str, v, what: str) -> None:
    a = np.asarray(v, dtype=float)
    ok = np.isfinite(a) & (a >= -FRACTION_TOL) & (a <= 1 + FRACTION_TOL)
    assert np.all(ok), f"{what}: {name} outside [0, 1]: {a[~ok].ravel()[:6]}"


def assert_nonnegative(name: str, v, what: str) -> None:
    a = np.asarray(v, dtype=float)
    assert np.all(a >= 0), f"{what}: {name} < 0 (a passive element cannot deliver mean power): {a[a < 0][:6]}"


# ----------------------------------------------------------------------------- API: linear models
def build_car(spec_):
    from regensus.mechanics.quarter_car import QuarterCar

    preset, over = spec_
    return QuarterCar.from_preset(preset, **over)


def check_simulation(r, what: str) -> None:
    """Every signal and ledger term finite; the ledger closes within the model's stated bound."""
    assert_fields_finite(r, what)
    for name in OUTPUT_NAMES:  # the CLI prints these RMS values: squares of finite signals may overflow
        assert math.isfinite(r.rms(name)), f"{what}: rms({name}) = {r.rms(name)} is not finite"
    assert math.isfinite(r.mean_power_motor_w), f"{what}: mean_power_motor_w = {r.mean_power_motor_w}"
    rel = r.energy.relative_residual
    # oracle: conservation of energy, road work = Δ stored + dissipated, to the model's stated bound
    assert rel <= LINEAR_RESIDUAL_BOUND, f"{what}: ledger relative residual {rel:.3g} > {LINEAR_RESIDUAL_BOUND:g}"


def check_harmonic(h, what: str) -> None:
    assert_fields_finite(h, what)
    assert_fraction("efficiency", h.efficiency, what)  # η = p_out / Σp ∈ [0, 1]
    for name in ("power_damper_w", "power_motor_w", "power_tire_w", "power_load_w"):
        assert_nonnegative(name, getattr(h, name), what)  # c ω² |x|² / 2 >= 0 for c >= 0
    for name in ("body_acceleration_rms", "tire_load_rms", "power_absorbed_w", "power_dissipated_total_w"):
        assert finite(getattr(h, name)), f"{what}: {name} not finite"


def check_random(s, what: str) -> None:
    assert_fields_finite(s, what)
    for k, v in s.to_dict().items():
        if isinstance(v, float):
            assert math.isfinite(v), f"{what}: {k} = {v}"
            assert v >= 0, f"{what}: {k} = {v} < 0 (an RMS, a speed or a passive mean power)"


def check_modal(m, what: str) -> None:
    assert_fields_finite(m, what)
    # passive system (c, c_t >= 0; M, K positive definite): eigenvalues in the closed left half-plane, ζ ∈ [0, 1]
    assert_fraction("damping_ratios", m.damping_ratios, what)
    fn = m.natural_frequencies_hz
    assert np.all(fn >= 0) and fn[0] <= fn[-1], f"{what}: natural frequencies {fn} not ascending and >= 0"


def check_loop(lp, c: float, b: float, f: float, what: str) -> None:
    assert_fields_finite(lp, what)
    # oracle: closed form ΔW = π c ω A², c_eq = c for any b (theory §3.5). Tolerance: 1e-6 of c plus the
    # rounding left by the inerter's b ω² x term, which integrates to zero exactly but not in floating point
    tol = 1e-6 * c + 1e-10 * b * 2 * math.pi * f
    assert abs(lp.equivalent_damping - c) <= tol, (
        f"{what}: c_eq = {lp.equivalent_damping!r}, expected {c!r} ± {tol:.3g}"
    )


def check_frequency(fr, what: str) -> None:
    assert_fields_finite(fr, what)
    assert finite(fr.magnitude) and finite(fr.phase_deg), f"{what}: magnitude or phase not finite"


# The failure categories the suite has found are kept as explicit examples (they run first, every time).
@FUZZ
@example(car=("li2019_car", {}), road="sine:2.0:1e+149", length=(1.0, 50.0), tdf=None, x0=None)  # found: rms overflowed
@example(car=("li2019_car", {}), road="sine:2.0:1e+152", length=(1.0, 50.0), tdf=None, x0=None)  # found: ledger NaN
@given(
    car=car_spec,
    road=road_string(CSV_ROAD),
    length=run_length(20.0),
    tdf=mix(st.none(), value(10.0)),
    x0=mix(st.none(), st.none(), st.lists(value(0.01), min_size=4, max_size=4), st.lists(value(0.01), max_size=5)),
)
def test_simulate(car, road, length, tdf, x0):
    from regensus.mechanics.time_domain import simulate
    from regensus.roads import parse_road

    duration, rate = length
    attempt(
        lambda: simulate(build_car(car), parse_road(road), duration, rate, x0=x0, tire_damping_frequency=tdf),
        lambda r: check_simulation(r, f"simulate({car}, {road!r}, {duration!r}, {rate!r}, x0={x0!r}, {tdf!r})"),
    )


@st.composite
def sampled_road(draw):
    """(time, road) samples: uniform grids of wild steps and origins, a sine of wild amplitude and frequency,
    now and then a wild spike, a perturbed grid, or mismatched lengths."""
    n = draw(mix(st.integers(3, 300), st.integers(3, 300), st.integers(3, 300), st.integers(0, 3)))
    dt = draw(mix(physical(1e-3), physical(1e-3), number(1e-3)))
    t0 = draw(mix(st.just(0.0), st.just(0.0), number(1.0)))
    with np.errstate(all="ignore"):
        t = t0 + np.arange(n) * dt
        amp, f = draw(mix(physical(0.01), number(0.01))), draw(mix(physical(2.0), number(2.0)))
        g = amp * np.sin(2 * np.pi * f * np.arange(n) * (dt if math.isfinite(dt) else 1.0))
    if n and draw(st.integers(0, 3)) == 0:
        g[draw(st.integers(0, n - 1))] = draw(number(0.01))
    if n > 2 and draw(st.integers(0, 5)) == 0:
        t = t.copy()
        t[draw(st.integers(1, n - 2))] += draw(number(dt if math.isfinite(dt) and dt else 1.0))
    if draw(st.integers(0, 19)) == 0:
        g = g[: max(n - 1, 0)]
    kind = draw(st.sampled_from(("array",) * 7 + ("list", "list", "2d")))
    if kind == "list":
        return t.tolist(), g.tolist()
    if kind == "2d":
        return t.reshape(1, -1), g.reshape(1, -1)
    return t, g


@FUZZ
@given(
    car=car_spec,
    samples=sampled_road(),
    tdf=mix(st.none(), value(10.0)),
    x0=mix(st.none(), st.none(), st.lists(value(0.01), min_size=4, max_size=4), st.lists(value(0.01), max_size=5)),
)
def test_simulate_samples(car, samples, tdf, x0):
    from regensus.mechanics.time_domain import simulate_samples

    t, g = samples
    attempt(
        lambda: simulate_samples(build_car(car), t, g, x0=x0, tire_damping_frequency=tdf),
        lambda r: check_simulation(r, f"simulate_samples({car}, n={np.size(t)}, x0={x0!r}, {tdf!r})"),
    )


def scalar_or_array(nominal: float) -> st.SearchStrategy[object]:
    """A value as :func:`value`, a list of them (maybe empty), or a float array of :func:`number`."""
    return mix(
        value(nominal),
        value(nominal),
        st.lists(value(nominal), min_size=0, max_size=6),
        st.lists(number(nominal), min_size=1, max_size=6).map(np.array),
    )


@st.composite
def design_mapping(draw):
    """A mapping of design arrays (canonical names) as the design studies pass to the harmonic kernel."""
    d = {}
    for k in ("m_s", "m_u", "k_s", "k_t"):
        if draw(st.integers(0, 15)):  # now and then one is missing
            d[k] = draw(scalar_or_array(SUSP_NOMINAL[k]))
    for k, nominal in (("c_s", 1000.0), ("c_e", 1500.0), ("b", 7.48)):
        if draw(st.booleans()):
            d[k] = draw(scalar_or_array(nominal))
    tire = draw(st.sampled_from(("none", "constant", "law")))
    if tire == "constant":
        d["c_t"] = draw(scalar_or_array(100.0))
    elif tire == "law":
        d["c_t_alpha"] = draw(value(2283.0))
        if draw(st.booleans()):
            d["c_t_beta"] = draw(value(-0.9667))
    if draw(st.integers(0, 3)) == 0:
        d["load_fraction"] = draw(value(0.5))
    if draw(st.integers(0, 15)) == 0:
        d["not_a_variable"] = 1.0
    return d


@FUZZ
@example(params=("li2019_car", {}), f=2.0, amp=1e152)  # found: power_motor_w was inf
@example(params=("li2019_car", {}), f=[], amp=[0.01, 0.01])  # found: shapes that do not broadcast: numpy ValueError
@given(params=mix(car_spec, car_spec, design_mapping()), f=scalar_or_array(2.0), amp=scalar_or_array(0.01))
def test_harmonic_response(params, f, amp):
    from regensus.analysis.harmonic import harmonic_response

    def run():
        p = build_car(params).params if isinstance(params, tuple) else params
        return harmonic_response(p, f, amp)

    attempt(run, lambda h: check_harmonic(h, f"harmonic_response({params}, {f!r}, {amp!r})"))


@FUZZ
@example(car=("li2019_car", {}), road_class="A", speed=20.0, band=None, n_points="abc")  # found: TypeError
@example(car=("li2019_car", {}), road_class="A", speed=20.0, band=None, n_points=5001.0)  # found: TypeError
@example(car=("li2019_car", {}), road_class="A", speed=20.0, band=None, n_points=10**12)  # found: MemoryError
@example(car=("li2019_car", {}), road_class="A", speed=20.0, band=None, n_points=2**60)  # found: ValueError: too big
@example(car=("li2019_car", {}), road_class="A", speed=20.0, band=(5e-324, 2.83), n_points=None)  # found: NaN RMS
@example(car=("li2019_car", {}), road_class="A", speed=5e-324, band=None, n_points=None)  # found: geomspace ValueError
@given(
    car=car_spec,
    road_class=mix(ROAD_CLASSES, st.sampled_from((None, 3, True))),
    speed=value(20.0),
    band=mix(st.none(), st.tuples(value(0.011), value(2.83)), st.sampled_from(((1.0,), "ab", 5.0))),
    n_points=mix(st.none(), integer((101, 5001))),
)
def test_random_road_statistics(car, road_class, speed, band, n_points):
    from regensus.analysis.random_road import random_road_statistics

    kw = {}
    if band is not None:
        kw["band"] = band
    if n_points is not None:
        kw["n_points"] = n_points
    attempt(
        lambda: random_road_statistics(build_car(car).params, road_class, speed, **kw),
        lambda s: check_random(s, f"random_road_statistics({car}, {road_class!r}, {speed!r}, {kw})"),
    )


@FUZZ
@example(car=("wang_hybrid", {}), tdf=1e-16)  # found: damping ratio NaN
@given(car=car_spec, tdf=mix(st.none(), st.none(), value(10.0)))
def test_modal_analysis(car, tdf):
    from regensus.analysis.modal import modal_analysis

    attempt(
        lambda: modal_analysis(build_car(car), tire_damping_frequency=tdf),
        lambda m: check_modal(m, f"modal_analysis({car}, {tdf!r})"),
    )


@FUZZ
@example(c=1500.0, b=7.48, f=2.0, a=0.01, n=20.48)  # found: c_eq off by 2e-4 (a silent wrong answer)
@example(c=1500.0, b=7.48, f=2.0, a=0.01, n=0)  # found: ZeroDivisionError
@example(c=1500.0, b=7.48, f=2.0, a=0.01, n=10**12)  # found: MemoryError
@example(c=1500.0, b=7.48, f=2.0, a=0.01, n=2**60)  # found: ValueError: array too big
@example(c=1500.0, b=7.48, f=2.0, a=0.01, n="abc")  # found: TypeError
@example(c=1500.0, b=7.48, f=2.0, a=(), n=None)  # found: ValueError: truth value of an empty array
@example(c=1500.0, b=7.48, f=2.0, a=None, n=None)  # found: TypeError
@example(c=1500.0, b=7.48, f=2.0, a=1e151, n=None)  # found: work_j inf
@example(c=1500.0, b=7.48, f=2.0, a=1e-162, n=None)  # found: ZeroDivisionError (A² underflows)
@given(c=value(1500.0), b=value(7.48), f=value(2.0), a=value(0.01), n=mix(st.none(), st.none(), integer((8, 2048))))
def test_damper_loop(c, b, f, a, n):
    from regensus.analysis.loop import damper_loop

    attempt(
        lambda: damper_loop(c, b, f, a) if n is None else damper_loop(c, b, f, a, samples_per_period=n),
        lambda lp: check_loop(lp, c, b, f, f"damper_loop({c!r}, {b!r}, {f!r}, {a!r}, samples_per_period={n!r})"),
    )


@FUZZ
@example(car=("li2019_car", {}), f=[1.7976931348623157e308], outputs=None)  # found: NaN gains
@given(
    car=car_spec,
    f=mix(
        st.none(),
        scalar_or_array(5.0),
        st.lists(number(5.0), min_size=1, max_size=4).map(lambda v: np.array([v, v])),  # 2-D
    ),
    outputs=mix(st.none(), st.lists(st.sampled_from([*OUTPUT_NAMES, "bogus"]), max_size=3)),
)
def test_frequency_response(car, f, outputs):
    from regensus.analysis.frequency import frequency_response

    attempt(
        lambda: frequency_response(build_car(car), f, outputs),
        lambda fr: check_frequency(fr, f"frequency_response({car}, {f!r}, {outputs!r})"),
    )


# ----------------------------------------------------------------------------- API: the harvesting chain
#: roads fast enough for a steady-state window within the chain's short runs (averaged: 1 s)
chain_road = st.tuples(log_uniform(5.0, 25.0), physical(0.005)).map(lambda t: f"sine:{t[0]!r}:{t[1]!r}")


@st.composite
def chain_case(draw, csv_path=None):
    """Keyword inputs of one harvesting-chain run: one in three physical throughout (the rig on its
    dynamometer or on a 5-25 Hz sine, physical control, a run near the duration cap), the rest anything."""
    if draw(st.sampled_from((True, False, False))):
        dyno = draw(st.booleans())
        fidelity = draw(st.sampled_from(("switched", "averaged"))) if dyno else "averaged"
        cap = 0.2 if fidelity == "switched" else 1.0
        return {
            "preset": "li2019_rig",
            "mech": {},
            "elec": draw(mix(st.just({}), st.just({}), st.just({"store": "supercap"}))),
            "drive": draw(physical(100.0).map(lambda w: f"constant-speed:{w!r}")) if dyno else draw(chain_road),
            "dyno": dyno,
            "control": draw(
                mix(
                    physical(1000.0).map(lambda c: f"constant:{c!r}"),
                    st.floats(0.1, 0.8).map(lambda d: f"fixed-duty:{d!r}"),
                    st.just("piecewise:0:800,0.05:1500"),
                )
            ),
            "fidelity": fidelity,
            "duration": draw(log_uniform(cap / 2, cap)),
            "lead": "car",
            "substeps": None,
            "resistive_load": None,
            "averaged_options": None,
        }
    fidelity = draw(st.sampled_from(("switched",) * 4 + ("averaged",) * 4 + ("bogus",)))
    cap = 0.2 if fidelity == "switched" else 1.0
    duration = draw(
        mix(
            log_uniform(cap / 4, cap),
            log_uniform(cap / 4, cap),
            log_uniform(1e-3, cap),
            st.sampled_from((0.0, -0.1, math.nan, math.inf, 1e-9, 1e12, 1e300)),
        )
    )
    dyno = draw(st.booleans())
    case = {
        "preset": draw(st.sampled_from(("li2019_rig",) * 6 + ("wang_hybrid", "li2019_car"))),
        "mech": draw(mix(st.just({}), susp_overrides)),
        "elec": draw(mix(st.just({}), elec_overrides)),
        "drive": draw(drive_string) if dyno else draw(mix(chain_road, chain_road, road_string(csv_path))),
        "dyno": dyno,
        "control": draw(control_string),
        "fidelity": fidelity,
        "duration": duration,
        "lead": draw(mix(*[st.just("car")] * 6, st.none(), value(0.016))),
        "substeps": draw(
            mix(st.none(), st.none(), st.none(), st.sampled_from((2, 3, 1, 0, -1, 1001)), integer((2, 64)))
        ),
        "resistive_load": draw(mix(st.none(), st.none(), st.none(), value(10.0))),
        "averaged_options": draw(
            mix(
                st.none(),
                st.none(),
                st.fixed_dictionaries({}, optional={"step_s": value(2e-4), "record_every_s": value(1e-3)}),
            )
        ),
    }
    return case


@FUZZ
@given(c=chain_case(CSV_ROAD))
def test_harvester_chain(c):
    from regensus.harvesting.chain import simulate_harvester
    from regensus.harvesting.drives import parse_drive
    from regensus.harvesting.references import parse_control
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters
    from regensus.roads import parse_road

    def run():
        car = QuarterCar.from_preset(c["preset"], **c["mech"])
        el = electrical_parameters("li2019_rig", c["elec"])
        ctl = parse_control(c["control"])
        drive = parse_drive(c["drive"]) if c["dyno"] else parse_road(c["drive"])
        kw = {"fidelity": c["fidelity"]}
        kw["lead"] = car.params.lead if c["lead"] == "car" else c["lead"]
        if c["fidelity"] == "switched":
            if c["substeps"] is not None:
                kw["substeps"] = c["substeps"]
            if c["resistive_load"] is not None:
                kw["resistive_load"] = c["resistive_load"]
        elif c["averaged_options"] is not None:
            kw["averaged_options"] = c["averaged_options"]
        return simulate_harvester(None if c["dyno"] else car, el, drive, ctl, c["duration"], **kw)

    def check(r):
        what = f"simulate_harvester({c})"
        summary = r.summary()
        for k, v in summary.items():
            if isinstance(v, (int, float, np.floating)) and not isinstance(v, bool):
                assert math.isfinite(float(v)), f"{what}: summary {k} = {v}"
            elif isinstance(v, list):
                assert all(math.isfinite(float(x)) for x in v), f"{what}: summary {k} = {v}"
        for k in ("efficiency_dcdc", "efficiency_system"):
            assert_fraction(k, summary[k], what)
        for k, v in r.signals.items():
            assert finite(v), f"{what}: signal {k} not finite"
        for k, v in r.ledger.items():
            assert math.isfinite(v), f"{what}: ledger {k} = {v}"
        rel = r.ledger["relative_residual"]
        event(f"chain relative residual <= 1e{math.ceil(math.log10(max(rel, 1e-300))):d}")
        bound = CHAIN_RESIDUAL_BOUND[r.fidelity]
        if bound is not None:
            # oracle: energy conservation over the chain (source work = Δ stored + losses + into the store),
            # to the bound the model states for its fidelity
            assert rel <= bound, f"{what}: ledger relative residual {rel:.3g} > {bound:g}"

    attempt(run, check)


# ----------------------------------------------------------------------------- CLI
runner = CliRunner()


def _reject_constant(name: str):
    raise AssertionError(f"JSON carries {name}, not a number")


def walk_json(obj, path: str = "$") -> None:
    """No null and no non-finite number anywhere (the ``warnings`` list holds strings)."""
    if obj is None:
        raise AssertionError(f"JSON null at {path}")
    if isinstance(obj, dict):
        for k, v in obj.items():
            walk_json(v, f"{path}.{k}")
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            walk_json(v, f"{path}[{i}]")
    elif isinstance(obj, float):
        assert math.isfinite(obj), f"JSON {path} = {obj}"


def error_lines(stderr: str, args: list[str]) -> None:
    lines = [ln for ln in stderr.splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("error:")]
    others = [ln for ln in lines if not ln.startswith(("error:", "warning:"))]
    assert len(errors) == 1 and not others, f"regensus {args}: stderr is not one error line: {stderr!r}"
    assert "Traceback" not in stderr, stderr


def check_cli(args: list[str]) -> None:
    """Exit 0 (JSON parses, no null or non-finite number), or 2/3 with exactly one ``error:`` line."""
    from regensus.cli import app

    res = runner.invoke(app, args)
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        raise AssertionError(f"regensus {args}: uncaught {type(res.exception).__name__}: {res.exception}") from (
            res.exception
        )
    assert res.exit_code in (0, 2, 3), f"regensus {args}: exit {res.exit_code}; stderr {res.stderr!r}"
    if res.exit_code == 0:
        event("answered")
        if "--json" in args:
            data = json.loads(res.stdout, parse_constant=_reject_constant)
            assert isinstance(data, dict), f"regensus {args}: JSON is not an object"
            assert all(isinstance(w, str) for w in data.get("warnings", [])), data.get("warnings")
            walk_json({k: v for k, v in data.items() if k != "warnings"})
        lines = [ln for ln in res.stderr.splitlines() if ln.strip()]
        assert all(ln.startswith("warning:") for ln in lines), f"regensus {args}: stderr {res.stderr!r}"
        return
    if res.exit_code == 2 and res.stderr.lstrip().startswith("Usage:"):
        # a usage error (click's parser): the console entry point makes it one line
        event("refused: usage error")
        code, _, err = run_main(args)
        assert code == 2, f"regensus {args}: entry point exit {code}; stderr {err!r}"
        error_lines(err, args)
        return
    event(f"refused: exit {res.exit_code}")
    error_lines(res.stderr, args)


PRESET_TOKEN = st.sampled_from((*PRESETS, *PRESETS, "nope", "", "li2019", "../li2019_car"))
ALL_NAMES = SUSP_NAMES + ELEC_NAMES


def _nominal(name: str) -> float:
    v = SUSP_NOMINAL.get(name, ELEC_NOMINAL.get(name, 1.0))
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) and v else 1.0


def set_token() -> st.SearchStrategy[str]:
    """``--set NAME=VALUE``: half a suspension name with a physical value, half anything."""
    good = st.sampled_from(SUSP_NAMES).flatmap(lambda n: phys_token(_nominal(n)).map(lambda v: f"{n}={v}"))
    val = mix(num_token(1000.0), st.sampled_from(("law", "none", "battery", "supercap", "true", "")))
    name = mix(st.sampled_from(ALL_NAMES), st.sampled_from(("bogus", "", " m_s", "K_S")))
    wild = st.builds(lambda n, v: f"{n}={v}", name, val)
    return mix(good, good, good, wild, wild, st.sampled_from(("m_s", "=", "m_s==1")))


@st.composite
def cli_args(draw, command: str, options: list[tuple[str, st.SearchStrategy[str], float]]):
    """``command`` with each option present with its probability (occasionally twice), --preset, --set and --json."""
    pairs: list[list[str]] = []
    for opt, strat, p in options:
        if draw(st.floats(0, 1)) < p:
            pairs.append([opt, draw(strat)])
            if draw(st.integers(0, 19)) == 0:
                pairs.append([opt, draw(strat)])
    if draw(st.booleans()):
        pairs.append(["--preset", draw(PRESET_TOKEN)])
    for s in draw(st.lists(set_token(), max_size=2)):
        pairs.append(["--set", s])
    pairs = draw(st.permutations(pairs))
    args = [command, *(x for p in pairs for x in p)]
    if draw(st.integers(0, 9)):
        args.append("--json")
    return args


@FUZZ
@given(args=cli_args("modes", []))
def test_cli_modes(args):
    check_cli(args)


@FUZZ
@example(["harmonic", "--frequency", "2", "--amplitude", "0.01", "--bogus"])  # click usage errors, one line each
@example(["harmonic", "--frequency", "abc", "--amplitude", "0.01", "--json"])
@example(["harmonic", "--amplitude", "0.01", "--json"])
@example(["harmonic", "--frequency", "2", "--amplitude", "0.01", "extra", "--json"])
@example(["harmonic", "--frequency", "2.0", "--amplitude", "1e152", "--json"])  # found: power was inf
@given(args=cli_args("harmonic", [("--frequency", cli_num(2.0), 0.95), ("--amplitude", cli_num(0.01), 0.95)]))
def test_cli_harmonic(args):
    check_cli(args)


@FUZZ
@example(["random", "--road-class", "A", "--speed", "5e-324", "--json"])  # found: geomspace ValueError
@given(
    args=cli_args(
        "random",
        [("--road-class", mix(ROAD_CLASSES, st.just("Z")), 0.95), ("--speed", cli_num(20.0), 0.95)],
    )
)
def test_cli_random(args):
    check_cli(args)


@FUZZ
@example(["loop", "--frequency", "2.0", "--amplitude", "1e+155", "--json"])  # found: OverflowError
@example(["loop", "--frequency", "2.0", "--amplitude", "5e-324", "--json"])  # found: ZeroDivisionError
@given(args=cli_args("loop", [("--frequency", cli_num(2.0), 0.95), ("--amplitude", cli_num(0.01), 0.95)]))
def test_cli_loop(args):
    check_cli(args)


@st.composite
def simulate_args(draw, csv_path):
    chain = draw(st.integers(0, 2)) == 0
    opts: list[tuple[str, st.SearchStrategy[str], float]] = []
    if chain:
        opts.append(("--road", mix(chain_road, road_string(csv_path)), 0.9))
        fid = draw(st.sampled_from(("switched", "averaged", "bogus")))
        cap = 0.2 if fid == "switched" else 1.0
        dur = mix(
            log_uniform(1e-3, cap).map(repr),
            log_uniform(1e-3, cap).map(repr),
            st.sampled_from(("0", "-1", "nan", "inf", "1e300", "x")),
        )
        opts += [("--duration", dur, 1.0), ("--fidelity", st.just(fid), 1.0)]
        opts += [("--control", control_string, 0.8), ("--drive", drive_string, 0.3)]
        args = draw(cli_args("simulate", opts))
        if "--control" not in args and "--drive" not in args:
            args[1:1] = ["--control", "constant:1000"]
        if "--preset" not in args and draw(st.integers(0, 3)):
            args[1:1] = ["--preset", "li2019_rig"]
        return args
    duration, rate = draw(run_length(20.0))
    opts += [
        ("--road", road_string(csv_path), 0.9),
        ("--duration", st.just(token(duration)), 1.0),
        ("--sample-rate", st.just(token(rate)), 0.8),
        ("--tire-damping-frequency", cli_num(10.0), 0.2),
    ]
    return draw(cli_args("simulate", opts))


@FUZZ
@example(["simulate", "--road", "sine:2.0:1e+149", "--duration", "1", "--sample-rate", "50", "--json"])
@given(args=simulate_args(CSV_ROAD))
def test_cli_simulate(args):
    check_cli(args)


RESPONSE_DIR = SCRATCH / "response"
(SCRATCH / "a_file").write_text("x")
RESPONSE_OUTPUTS = st.sampled_from(
    (str(RESPONSE_DIR),) * 4 + (str(SCRATCH / "a_file"), str(SCRATCH / "a_file" / "x"), "/proc/fuzz")
)


@FUZZ_SLOW
@given(
    args=cli_args(
        "response",
        [
            ("--f-min", cli_num(0.1), 0.7),
            ("--f-max", cli_num(100.0), 0.7),
            (
                "--points",
                mix(
                    st.integers(2, 600).map(str),
                    st.integers(2, 600).map(str),
                    st.integers(-2, 1).map(str),
                    st.sampled_from(("10**9", "1e3", "x", "99999999999999999999")),
                ),
                0.7,
            ),
            ("--output", RESPONSE_OUTPUTS, 1.0),
        ],
    )
)
def test_cli_response(args):
    check_cli(args)
