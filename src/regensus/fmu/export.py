"""Write an FMI 2.0 co-simulation FMU of a linear suspension model: C sources, modelDescription.xml, a binary.

The FMU is native and self-contained: ``sources/`` holds the generated C file (C99 and libm only, see
``template.c``) and the three FMI 2.0 headers (2-clause BSD, Modelica Association), copied at export time from
the installed ``fmpy`` package; ``binaries/linux64/<identifier>.so`` is compiled with the C compiler ``cc`` (or
``$CC``) when there is one. Without a compiler the export warns and writes a sources-only FMU, which an importer
compiles itself (``fmpy compile FILE.fmu``, or any C compiler). Theory §11 has the stepping; docs/howto-fmu.md
the use.
"""

from __future__ import annotations

import datetime
import hashlib
import importlib.util
import math
import os
import platform
import shutil
import subprocess
import sys
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING
from xml.sax.saxutils import escape, quoteattr

from regensus.checks import plausibility, warnings_about
from regensus.errors import RegensusError, SettingsError
from regensus.fmu.model import UNITS, FmuModel, c_float, fmu_model
from regensus.version import __version__

if TYPE_CHECKING:
    from regensus.fmu.chain import ChainModel

#: the FMI 2.0 headers an FMU's sources include
HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: largest number of substeps per communication step (the C code's MAX_SUBSTEPS)
MAX_SUBSTEPS = 1_000_000
#: seconds a compilation may take
COMPILE_TIMEOUT_S = 120.0
TEMPLATE = Path(__file__).with_name("template.c")


@dataclass(frozen=True)
class FmuExport:
    """What :func:`export_fmu` wrote."""

    path: Path
    identifier: str
    guid: str
    kind: str  #: "quarter", "half" or "full"
    substeps: int
    binary: str | None  #: the binary's path inside the FMU, or None (sources only)
    model: FmuModel | ChainModel

    def to_dict(self) -> dict:
        m = self.model
        return {
            "fmu": str(self.path),
            "model_identifier": self.identifier,
            "guid": self.guid,
            "model": self.kind,
            "fmi_version": "2.0",
            "fmi_type": "co-simulation",
            "substeps": self.substeps,
            "binary": self.binary,
            "sources": [f"sources/{self.identifier}.c", *(f"sources/{h}" for h in HEADERS)],
            "inputs": [v.name for v in m.inputs],
            "outputs": [v.name for v in m.outputs],
            "parameters": {p.name: p.value for p in m.parameters},
            "parameter_units": {p.name: p.unit for p in m.parameters},
            **(
                {"fixed_at_export": {f"{k}_hz" if k.endswith("frequency") else k: v for k, v in m.fixed.items()}}
                if m.fixed
                else {}
            ),
            "harvested_power": m.harvest_note,
        }


def fmi_headers() -> Path:
    """The folder of the FMI 2.0 headers in the installed ``fmpy`` package; :class:`SettingsError` without it."""
    spec = importlib.util.find_spec("fmpy")
    if spec is None or spec.origin is None:
        raise SettingsError(
            "the FMU's sources need the FMI 2.0 headers, which come with fmpy: pip install 'regensus[fmu]' "
            "(or pip install fmpy)"
        )
    folder = Path(spec.origin).parent / "c-code"
    missing = [h for h in HEADERS if not (folder / h).is_file()]
    if missing:
        raise SettingsError(f"the installed fmpy has no {', '.join(missing)} in {folder}: reinstall fmpy (>= 0.3.20)")
    return folder


def platform_folder() -> tuple[str, str] | None:
    """(FMI 2.0 platform folder, shared-library suffix) of this machine, or None where FMI 2.0 names none."""
    machine = platform.machine().lower()
    if machine not in ("x86_64", "amd64"):
        return None
    if sys.platform.startswith("linux"):
        return "linux64", ".so"
    if sys.platform == "darwin":
        return "darwin64", ".dylib"
    return None


def c_source(model, guid: str, substeps: int) -> str:
    """The FMU's C source for ``model`` (its template, ``template.c`` or ``template_chain.c``)."""
    text = TEMPLATE.with_name(model.template).read_text(encoding="utf-8")
    # the calls every model shares, pasted first: the substitutions below reach them too (their @@IDENT@@)
    text = text.replace("@@FMI2_STUBS@@", TEMPLATE.with_name("fmi2_stubs.c").read_text(encoding="utf-8"))
    pars = model.parameters
    subs = {
        "IDENT": model.identifier,
        "VERSION": __version__,
        "GUID": guid,
        "NP": str(len(pars)),
        "PAR_NAMES": ", ".join(f'"{p.name}"' for p in pars),
        "PAR_LO": ", ".join(c_float(p.lo) for p in pars),
        "PAR_HI": ", ".join(c_float(p.hi) for p in pars),
        "PAR_START": ", ".join(c_float(p.value) for p in pars),
        "SUBSTEPS": str(substeps),
        **model.c_subs(),
    }
    for k, v in subs.items():
        text = text.replace(f"@@{k}@@", v)
    return text


def _unit(u: str) -> str:
    return UNITS[u][0]


def model_description(
    model: FmuModel | ChainModel, guid: str, substeps: int, step_size: float, stop_time: float
) -> str:
    """modelDescription.xml: value references as the C code's (inputs, outputs, states, parameters)."""
    q = quoteattr
    rows: list[str] = []
    index = 0
    outputs_idx: list[int] = []

    def var(name, vr, causality, variability, desc, unit, start=None, initial=None, extra=""):
        nonlocal index
        index += 1
        attrs = f'name={q(name)} valueReference="{vr}" causality="{causality}" variability="{variability}"'
        if initial:
            attrs += f' initial="{initial}"'
        attrs += f" description={q(desc)}"
        real = f"<Real unit={q(_unit(unit))}" + (f' start="{start!r}"' if start is not None else "") + extra + "/>"
        rows.append(f"    <ScalarVariable {attrs}>\n      {real}\n    </ScalarVariable>")
        return index

    vr = 0
    for v in model.inputs:
        var(v.name, vr, "input", "continuous", v.description, v.unit, start=v.start)
        vr += 1
    for v in model.outputs:
        outputs_idx.append(var(v.name, vr, "output", "continuous", v.description, v.unit, initial="calculated"))
        vr += 1
    for v in model.states:
        var(v.name, vr, "local", "continuous", f"state: {v.description}", v.unit, initial="calculated")
        vr += 1
    for p in model.parameters:
        extra = ""
        if math.isfinite(p.lo):
            extra += f' min="{p.lo!r}"'
        if math.isfinite(p.hi):
            extra += f' max="{p.hi!r}"'
        var(p.name, vr, "parameter", "tunable", p.description, p.unit, start=p.value, initial="exact", extra=extra)
        vr += 1
    index += 1
    rows.append(
        f'    <ScalarVariable name="substeps" valueReference="0" causality="parameter" variability="tunable" '
        f'initial="exact" description={q(model.substeps_note)}>\n'
        f'      <Integer start="{substeps}" min="1" max="{MAX_SUBSTEPS}"/>\n    </ScalarVariable>'
    )
    used = sorted(
        {_unit(v.unit) for v in (*model.inputs, *model.outputs, *model.states)}
        | {_unit(p.unit) for p in model.parameters}
    )
    by_name = {name: exps for name, exps in UNITS.values()}
    units = []
    for name in used:
        exps = by_name[name]
        base = " ".join(f'{k}="{v}"' for k, v in exps.items() if k != "factor")
        if "factor" in exps:
            base += f' factor="{exps["factor"]}"'
        units.append(f"    <Unit name={q(name)}><BaseUnit {base}/></Unit>" if base else f"    <Unit name={q(name)}/>")
    desc = model.describe()
    now = datetime.datetime.now(datetime.UTC).replace(microsecond=0).isoformat().replace("+00:00", "Z")
    outs = "\n".join(f'      <Unknown index="{i}"/>' for i in outputs_idx)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName={q(model.identifier)}
  guid="{guid}"
  description={q(desc)}
  generationTool="regensus {escape(__version__)}"
  generationDateAndTime="{now}"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="{model.identifier}"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false">
    <SourceFiles>
      <File name="{model.identifier}.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
{chr(10).join(units)}
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stopTime="{stop_time!r}" stepSize="{step_size!r}"/>
  <ModelVariables>
{chr(10).join(rows)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{outs}
    </Outputs>
    <InitialUnknowns>
{outs}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def _compiler(compiler: str | None) -> str | None:
    if compiler is None:
        return None
    name = os.environ.get("CC", "cc") if compiler == "auto" else compiler
    return shutil.which(name)


def compile_binary(source: Path, include: Path, out: Path, cc: str) -> None:
    """Compile the FMU's C source into the shared library ``out``; :class:`RegensusError` naming the compiler's
    first error line when it fails."""
    cmd = [cc, "-shared", "-fPIC", "-O2", "-std=c99", "-I", str(include), "-o", str(out), str(source), "-lm"]
    try:
        res = subprocess.run(cmd, capture_output=True, text=True, timeout=COMPILE_TIMEOUT_S, check=False)
    except subprocess.TimeoutExpired:
        raise RegensusError(f"compiling the FMU with {cc} took over {COMPILE_TIMEOUT_S:g} s") from None
    if res.returncode != 0:
        first = next((ln for ln in res.stderr.splitlines() if "error" in ln), res.stderr.strip()[:200])
        raise RegensusError(f"compiling the FMU with {cc} failed: {first.strip()}")


def _check_inputs(path, substeps, step_size, stop_time) -> Path:
    if not isinstance(path, (str, os.PathLike)) or not str(path).strip():
        raise SettingsError("the FMU's path must be a file name ending in .fmu")
    p = Path(path)
    if p.suffix.lower() != ".fmu":
        raise SettingsError(f"the FMU's file name must end in .fmu, got '{p.name}'")
    if p.is_dir():
        raise SettingsError(f"'{p}' is a folder: give a file name ending in .fmu")
    from regensus.files import check_output_folder

    check_output_folder(p.parent, "the FMU's folder")  # a file in the way, /proc, /sys, /dev, not writable
    if not p.parent.is_dir():
        raise SettingsError(f"the folder '{p.parent}' does not exist: create it first or write the FMU elsewhere")
    if isinstance(substeps, bool) or not isinstance(substeps, int) or not 1 <= substeps <= MAX_SUBSTEPS:
        raise SettingsError(f"substeps must be a whole number in [1, {MAX_SUBSTEPS}], got {substeps!r}")
    for name, v in (("step_size", step_size), ("stop_time", stop_time)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not (math.isfinite(v) and v > 0):
            raise SettingsError(f"{name} must be a number > 0 s, got {v!r}")
    if step_size > stop_time:
        raise SettingsError(f"step_size ({step_size:g} s) must not exceed stop_time ({stop_time:g} s)")
    return p


def export_fmu(
    system,
    path,
    substeps: int = 1,
    step_size: float = 1e-3,
    stop_time: float | None = None,
    identifier: str | None = None,
    tire_damping_frequency: float | None = None,
    compiler: str | None = "auto",
    electrical=None,
) -> FmuExport:
    """Write an FMI 2.0 co-simulation FMU of ``system`` to ``path``.

    Parameters
    ----------
    system : QuarterCar or Vehicle
        The linear quarter car, or the half or full car.
    path : str or path-like
        The FMU file, ending in ``.fmu``; replaced if it exists.
    substeps : int, default 1
        Exact first-order-hold substeps per communication step (the ``substeps`` parameter's start value; the
        stepping is exact at any step, substeps only add states between communication points).
    step_size, stop_time : float
        The DefaultExperiment's communication step and stop time [s] (default: 10 s, or 10 steps if longer).
    identifier : str, optional
        The modelIdentifier (a C identifier). Default: the label (the preset's name), with ``_half`` or
        ``_full`` for a vehicle.
    tire_damping_frequency : float, optional
        Frequency [Hz] at which a quarter car's tire damping law is frozen (see :func:`fmu_model`).
    compiler : str or None, default "auto"
        The C compiler for the binary: "auto" (``$CC`` or ``cc`` on the PATH), a command, or None for a
        sources-only FMU. With "auto" and no compiler found the export warns and writes sources only.
    electrical : ElectricalParameters, optional
        The harvesting chain of a quarter car (``electrical_parameters(preset)``): the FMU then runs the averaged
        chain (PMSM, bridge, buck-boost, store and the damping controller, theory §3.2, §11) as regensus's averaged
        model does, with the damping reference ``c_ref`` an input; ``substeps`` are then its least midpoint steps per
        communication step (raised to keep each at most the ``step_max`` parameter).

    Returns
    -------
    FmuExport

    Raises
    ------
    SettingsError
        For a bad path, substeps, step or stop time, a system that is not a linear suspension model, or no fmpy
        (the FMI headers).
    ParameterError
        For a nonlinear damper.
    RegensusError
        When a named compiler is missing or the compilation fails.

    References
    ----------
    .. [1] regensus theory manual, docs/theory.md §11 (the FMU's stepping), §8.1–§8.2 (exact time stepping).
    """
    if stop_time is None and isinstance(step_size, (int, float)) and not isinstance(step_size, bool):
        stop_time = max(10.0, 10.0 * step_size) if math.isfinite(step_size) else 10.0
    p = _check_inputs(path, substeps, step_size, stop_time)
    assert step_size is not None and stop_time is not None  # _check_inputs refuses None
    model = _export_model(system, electrical, identifier, tire_damping_frequency)
    headers = fmi_headers()  # without fmpy: refused before anything is generated
    guid = _guid(model, substeps, float(step_size), float(stop_time))
    src = c_source(model, guid, substeps)
    xml = model_description(model, guid, substeps, float(step_size), float(stop_time))
    cc = _compiler(compiler)
    if compiler not in (None, "auto") and cc is None:
        raise RegensusError(f"the C compiler '{compiler}' was not found: install it or leave the compiler to 'auto'")
    binary = _write_fmu(p, model, src, xml, headers, cc, compiler)
    return FmuExport(p, model.identifier, guid, model.kind, substeps, binary, model)


def _export_model(system, electrical, identifier, tire_damping_frequency) -> FmuModel | ChainModel:
    """The model the FMU steps: the harvesting chain's with ``electrical`` (which takes a constant c_t), else the
    linear quarter car's (its c_t(f) law frozen at ``tire_damping_frequency``)."""
    if electrical is not None:
        from regensus.fmu.chain import chain_model

        if tire_damping_frequency is not None:
            raise SettingsError(
                "tire_damping_frequency freezes the linear model's c_t(f) law, and the harvesting chain takes a "
                "constant c_t: leave it unset"
            )
        return chain_model(system, electrical, identifier)
    return fmu_model(system, identifier, tire_damping_frequency)


def _guid(model, substeps: int, step_size: float, stop_time: float) -> str:
    """The FMU's GUID: a UUID5 of the package version and everything the archive holds (the model's identifier,
    kind, code and parameters, and the XML's other start values), so the same export gives the same GUID."""
    key = hashlib.sha256(
        "|".join(
            [
                model.identifier,
                model.kind,
                model.code,
                repr([(q.name, q.value) for q in model.parameters]),
                repr((substeps, step_size, stop_time)),  # the other start values of the XML
            ]
        ).encode()
    ).hexdigest()
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"regensus-fmu:{__version__}:{key}")) + "}"


def _write_fmu(p: Path, model, src: str, xml: str, headers: Path, cc, compiler) -> str | None:
    """Write the archive ``p`` (through ``p.part``, replaced at the end): the model description, the C sources
    and the FMI headers (from the folder ``headers``) and, with a compiler ``cc`` on a platform FMI 2.0 names, the binary compiled here; without one,
    a sources-only FMU and a warning when a compiler was asked for. Returns the binary's path in the archive."""
    target = platform_folder()
    binary = None
    with tempfile.TemporaryDirectory(prefix="regensus-fmu-") as tmp:
        t = Path(tmp)
        (t / f"{model.identifier}.c").write_text(src, encoding="utf-8")
        for h in HEADERS:
            shutil.copyfile(headers / h, t / h)
        lib = None
        if cc is not None and target is not None:
            lib = t / f"{model.identifier}{target[1]}"
            compile_binary(t / f"{model.identifier}.c", t, lib, cc)
            binary = f"binaries/{target[0]}/{lib.name}"
        elif compiler is not None:
            why = (
                "no C compiler (cc) found"
                if cc is None
                else f"FMI 2.0 names no binaries folder for {sys.platform}/{platform.machine()}"
            )
            with warnings_about(""):  # about this machine's tools, not the design
                plausibility(
                    f"{why}: wrote a sources-only FMU ({p.name}); an importer compiles its sources/ "
                    "(e.g. fmpy compile), or install a C compiler (apt-get install gcc) and export again"
                )
        part = p.with_name(p.name + ".part")
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            z.writestr("modelDescription.xml", xml)
            z.write(t / f"{model.identifier}.c", f"sources/{model.identifier}.c")
            for h in HEADERS:
                z.write(t / h, f"sources/{h}")
            if lib is not None and binary is not None:
                z.write(lib, binary)
        os.replace(part, p)
    return binary
