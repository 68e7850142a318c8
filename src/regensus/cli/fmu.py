"""The ``fmu`` command group: ``regensus fmu export`` writes an FMI 2.0 co-simulation FMU (docs/howto-fmu.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from regensus.cli.common import JsonOpt, SetOpt, emit, guard, is_vehicle, model, vehicle
from regensus.errors import SettingsError

#: the group's help, and its line in `regensus --help` (whole: click would cut it with '...')
HELP = (
    "Export a linear model, or a quarter car with its averaged harvesting chain, as a native FMI 2.0 co-simulation "
    "FMU (no Python needed to run it)."
)
app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help=HELP)

#: --model values: the quarter car of a quarter-car preset, the half or full car of a vehicle preset
FMU_MODELS = ("quarter", "half", "full")
#: --chain values: the averaged harvesting chain of a preset with one, or the linear model without it
FMU_CHAINS = ("averaged", "none")


def chain_refusal(preset: str, chain: str | None, vehicle_preset: bool, has_chain: bool) -> str | None:
    """The one-line refusal of ``--chain`` on ``preset``, or None (theory §11)."""
    if chain is None:
        return None
    if chain not in FMU_CHAINS:
        return f"--chain must be averaged or none, got '{chain}'"
    if vehicle_preset and not has_chain:
        return (
            f"--chain chooses whether a preset's harvesting chain goes into the FMU, and '{preset}' is a "
            "vehicle without one: drop --chain"
        )
    if vehicle_preset and chain == "averaged":
        return (
            f"--chain averaged: the chain at every corner of a vehicle ('{preset}') is not in the FMU export yet (the "
            "quarter car's averaged chain is: li2019_rig); --chain none exports the vehicle's linear mechanics"
        )
    if not has_chain:
        return (
            f"--chain chooses whether the preset's harvesting chain goes into the FMU, and preset '{preset}' has none "
            "([electrical] table): use li2019_rig, or drop --chain (the linear model)"
        )
    return None


def chain_unread(mech, elec, el) -> str | None:
    """One line naming the first ``--set`` name the chain FMU does not read, and what to set instead; else None."""
    from regensus.harvesting.chain import AVERAGED_UNREAD, CHAIN_UNREAD_CAR, unread_parameter
    from regensus.harvesting.references import ConstantDamping

    for n in mech:
        if n == "c_e":
            return (
                "--set c_e is not read by the chain FMU: its damping is the damping controller's reference, the FMU's "
                "input c_ref (N·s/m, set by the importer); drop it, or export the linear model with --chain none"
            )
        if n in CHAIN_UNREAD_CAR:
            return f"--set {n} is not read by the chain FMU: it is {CHAIN_UNREAD_CAR[n]}"
    for n in elec:
        if n in AVERAGED_UNREAD:
            return (
                f"--set {n} is a switched-fidelity setting, and the chain FMU runs the averaged model (no encoder or "
                "ADC quantisation, the controller once per step): drop it"
            )
    return unread_parameter(
        [], [n for n in elec if n not in AVERAGED_UNREAD], el, "averaged", ConstantDamping(1.0), False
    )


def export(
    preset: str = typer.Option(..., "--preset", "-p", help="parameter preset (see `regensus presets`)"),
    sets: Optional[list[str]] = SetOpt,
    model_name: Optional[str] = typer.Option(
        None,
        "--model",
        help="quarter (quarter-car presets), half or full (vehicle presets); default: quarter or full by the preset",
    ),
    output: Path = typer.Option(..., "--output", "-o", help="the FMU file to write, ending in .fmu (replaced)"),
    substeps: int = typer.Option(1, "--substeps", help="exact first-order-hold substeps per communication step"),
    step_size: float = typer.Option(
        1e-3, "--step-size", help="the FMU's default communication step [s] (its DefaultExperiment)"
    ),
    tire_damping_frequency: Optional[float] = typer.Option(
        None,
        "--tire-damping-frequency",
        help="[Hz] freeze a quarter car's tire damping law c_t(f) here (default: the wheel-hop frequency)",
    ),
    chain: Optional[str] = typer.Option(
        None,
        "--chain",
        help="averaged: the quarter car with its averaged harvesting chain (PMSM, bridge, buck-boost, store, the "
        "damping controller; input c_ref) | none: the linear model; presets with an electrical chain only "
        "[default: averaged on them]",
    ),
    as_json: bool = JsonOpt,
):
    """Write an FMI 2.0 co-simulation FMU of a preset (C sources, and a binary when a C compiler is found).

    Inputs: the road height x_g and its rate v_g under each wheel; outputs: body accelerations, strokes, tire
    loads, motor and harvested power per corner and the energies; parameters: the preset's symbols, tunable.
    A preset with an electrical chain (li2019_rig) exports its quarter car with the averaged chain (--chain none:
    the linear model): the damping reference c_ref is an input, and the outputs add the generator current, the
    DC link, the store's voltage, current, charge and state of charge, and the energy ledger.
    """
    from regensus.fmu import export_fmu

    if model_name is not None and model_name not in FMU_MODELS:
        raise SettingsError(f"--model must be quarter, half or full, got '{model_name}'")
    vehicle_preset = is_vehicle(preset)
    with_chain = False
    if chain is not None or not vehicle_preset:
        from regensus.cli.simulate import has_chain

        chain_present = has_chain(preset)
        why = chain_refusal(preset, chain, vehicle_preset, chain_present)
        if why is not None:
            raise SettingsError(why)
        with_chain = chain_present and chain != "none" and not vehicle_preset
    if with_chain:
        if model_name in ("half", "full"):
            raise SettingsError(
                f"--model {model_name} applies to vehicle presets (generic_sedan, generic_sedan_emd); preset "
                f"'{preset}' is a quarter car: use --model quarter or leave --model out"
            )
        return export_chain(preset, sets, output, substeps, step_size, tire_damping_frequency, as_json)
    system, chain_left_out = _linear_system(preset, sets, model_name, chain, vehicle_preset)
    result = export_fmu(
        system,
        output,
        substeps=substeps,
        step_size=step_size,
        tire_damping_frequency=tire_damping_frequency,
    )
    if chain_left_out:  # the chain at every corner is not exported: say so, never silently (after the export:
        import warnings  # a refused export prints its one line only)

        from regensus.errors import PlausibilityWarning

        warnings.warn(
            f"{preset}: the FMU holds the vehicle's linear mechanics only: its harvesting chain at every corner "
            "is not in the FMU export yet (the quarter car's averaged chain is: li2019_rig); --chain none says so",
            PlausibilityWarning,
            stacklevel=1,
        )
    data = result.to_dict()
    if not as_json:  # a human table: each parameter's value with its unit, in one table
        units = data.pop("parameter_units")
        data["parameters"] = {k: f"{v:.6g} {units[k]}" for k, v in data["parameters"].items()}
    emit(as_json, data, f"FMU of {preset}")


def _linear_system(preset: str, sets, model_name: str | None, chain: str | None, vehicle_preset: bool):
    """The system ``fmu export`` writes without a chain: the vehicle (half or full, by ``--model``) or the
    quarter car of ``preset`` with ``--set``, and whether a vehicle's chain at every corner is left out (it is
    not in the export yet; the caller warns). ``--chain none`` refuses the chain's ``--set`` names."""
    chain_left_out = False
    if chain == "none" and not vehicle_preset:  # a vehicle's --set names are checked by vehicle() below
        from regensus.cli.common import overrides

        elec = overrides(sets)[1]
        if elec:
            name = next(iter(elec))
            raise SettingsError(
                f"--set {name} sets the harvesting chain, and --chain none exports the linear model without it: drop "
                f"--set {name}, or drop --chain none"
            )
    if vehicle_preset:
        if model_name == "quarter":
            raise SettingsError(
                f"preset '{preset}' is a vehicle: --model half or full (or a quarter-car preset for --model quarter)"
            )
        system = vehicle(preset, sets, model_name or "full")
        from regensus.cli.simulate import has_chain

        chain_left_out = chain is None and has_chain(preset)
    else:
        if model_name in ("half", "full"):
            raise SettingsError(
                f"--model {model_name} applies to vehicle presets (generic_sedan, generic_sedan_emd); preset "
                f"'{preset}' is a quarter car: use --model quarter or leave --model out"
            )
        system = model(preset, sets)
    return system, chain_left_out


def export_chain(preset, sets, output, substeps, step_size, tire_damping_frequency, as_json) -> None:
    """``fmu export`` of a preset with an electrical chain: the quarter car with its averaged chain."""
    from regensus.cli.common import overrides
    from regensus.fmu import export_fmu
    from regensus.mechanics.quarter_car import QuarterCar
    from regensus.parameters.presets import electrical_parameters

    if tire_damping_frequency is not None:
        raise SettingsError(
            "--tire-damping-frequency freezes the linear model's c_t(f) law, and the harvesting chain takes a constant "
            "c_t: drop it (or export the linear model with --chain none)"
        )
    mech, elec = overrides(sets)
    car = QuarterCar.from_preset(preset, **mech)
    el = electrical_parameters(preset, elec)
    why = chain_unread(mech, elec, el)
    if why is not None:
        raise SettingsError(why)
    result = export_fmu(car, output, substeps=substeps, step_size=step_size, electrical=el)
    data = result.to_dict()
    if not as_json:
        units = data.pop("parameter_units")
        data["parameters"] = {k: f"{v:.6g} {units[k]}" for k, v in data["parameters"].items()}
    emit(as_json, data, f"FMU of {preset} with its averaged harvesting chain")


app.command("export", short_help=" ".join((export.__doc__ or "").split("\n\n")[0].split()))(guard(export))
