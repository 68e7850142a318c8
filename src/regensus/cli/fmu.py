"""The ``fmu`` command group: ``regensus fmu export`` writes an FMI 2.0 co-simulation FMU (docs/howto-fmu.md)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from regensus.cli.common import JsonOpt, SetOpt, emit, guard, is_vehicle, model, vehicle
from regensus.errors import SettingsError

#: the group's help, and its line in `regensus --help` (whole: click would cut it with '...')
HELP = "Export a linear model as a native FMI 2.0 co-simulation FMU (no Python needed to run it)."
app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help=HELP)

#: --model values: the quarter car of a quarter-car preset, the half or full car of a vehicle preset
FMU_MODELS = ("quarter", "half", "full")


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
    as_json: bool = JsonOpt,
):
    """Write an FMI 2.0 co-simulation FMU of a preset (C sources, and a binary when a C compiler is found).

    Inputs: the road height x_g and its rate v_g under each wheel; outputs: body accelerations, strokes, tire
    loads, motor and harvested power per corner and the energies; parameters: the preset's symbols, tunable.
    """
    from regensus.fmu import export_fmu

    if model_name is not None and model_name not in FMU_MODELS:
        raise SettingsError(f"--model must be quarter, half or full, got '{model_name}'")
    if is_vehicle(preset):
        if model_name == "quarter":
            raise SettingsError(
                f"preset '{preset}' is a vehicle: --model half or full (or a quarter-car preset for --model quarter)"
            )
        system = vehicle(preset, sets, model_name or "full")
    else:
        if model_name in ("half", "full"):
            raise SettingsError(
                f"--model {model_name} applies to vehicle presets (generic_sedan, generic_sedan_emd); preset "
                f"'{preset}' is a quarter car: use --model quarter or leave --model out"
            )
        system = model(preset, sets)
    result = export_fmu(
        system,
        output,
        substeps=substeps,
        step_size=step_size,
        tire_damping_frequency=tire_damping_frequency,
    )
    data = result.to_dict()
    if not as_json:  # a human table: each parameter's value with its unit, in one table
        units = data.pop("parameter_units")
        data["parameters"] = {k: f"{v:.6g} {units[k]}" for k, v in data["parameters"].items()}
    emit(as_json, data, f"FMU of {preset}")


app.command("export", short_help=" ".join((export.__doc__ or "").split("\n\n")[0].split()))(guard(export))
