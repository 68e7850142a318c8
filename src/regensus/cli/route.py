"""``regensus route``: the energy a vehicle (or quarter car) harvests over a route file (theory §9.6)."""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import typer

from regensus.cli.common import JsonOpt, ModelOpt, SetOpt, emit, is_vehicle, model, refuse_vehicle_options, vehicle


def route_command(
    route_file: Path = typer.Argument(
        ...,
        help="route TOML: [[segment]] entries of road_class + speed_m_s + length_m (stationary ISO 8608), "
        "profile = CSV (distance [m], left [m], right [m]) + speed_m_s, or speed_trace = CSV (time [s], "
        "speed [m/s]) + road_class; optional consumption_wh_per_km [Wh/km]",
    ),
    preset: str = typer.Option(
        "generic_sedan_emd", "--preset", "-p", help="vehicle or quarter-car preset (see `regensus presets`)"
    ),
    set_: Optional[list[str]] = SetOpt,
    model_name: str = ModelOpt,
    as_json: bool = JsonOpt,
):
    """Harvested energy per corner and in total [Wh], Wh/100 km, mean power [W], comfort and road holding per
    segment of a route (stationary segments exact spectral, profiles and speed traces exact time stepping)."""
    from regensus.studies.route import read_route, run_route

    refuse_vehicle_options(preset, model=(model_name, "full"))
    car = vehicle(preset, set_, model_name, chain=True) if is_vehicle(preset) else model(preset, set_)
    route = read_route(route_file)
    result = run_route(route, car)
    data = {"preset": preset, "route": str(route_file), **result.to_dict()}
    if not as_json:  # the human table of segments without each segment's corners (they are in the JSON)
        data["segments"] = [{k: v for k, v in s.items() if k != "corners"} for s in data["segments"]]
    emit(as_json, data, f"{preset}: {route.title}")
