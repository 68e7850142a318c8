"""The one time-response type of :func:`regensus.simulation.simulate` (python-control's ``TimeResponseData`` is
the model): time, the signals (per corner on a vehicle), the ledger, the warnings, a table, a plot and the
summary the CLI prints.

It wraps the engine's own result (:attr:`TimeResponse.result`: a
:class:`~regensus.mechanics.time_domain.SimulationResult`, its nonlinear and tire-network kinds, a
:class:`~regensus.harvesting.result.HarvestResult` or a
:class:`~regensus.mechanics.vehicle_time.VehicleSimulationResult`), so no engine's numbers change: every value is
the engine's, read through one interface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np


@dataclass(frozen=True)
class TimeResponse:
    """A time-domain run, whatever engine ran it.

    Attributes
    ----------
    engine : str
        The engine that ran (:data:`regensus.simulation.engines.ENGINES`): ``linear``, ``tire-network``,
        ``nonlinear``, ``semi-active``, ``chain-switched``, ``chain-averaged``, ``vehicle-linear``, …
    result
        The engine's own result, unchanged (its methods stay available).
    label : str
        The system's label (a preset's name).
    warnings : tuple of str
        The plausibility warnings the run raised (they were emitted as well).
    corners : tuple of str
        ``("qc",)`` for the quarter car and the chain, the vehicle's corners otherwise.
    """

    engine: str
    result: Any = field(repr=False)
    label: str = ""
    warnings: tuple[str, ...] = ()
    corners: tuple[str, ...] = ("qc",)
    #: what the summary adds (the law and its machine of a semi-active or chain run, the vehicle's road, …)
    info: dict[str, Any] = field(default_factory=dict, repr=False, compare=False)

    def __getattr__(self, name: str):
        """Anything else is the engine's result's (``.energy``, ``.states``, ``.rms(…)``, ``.mean_power_motor_w``
        of a quarter-car run, as :func:`regensus.mechanics.time_domain.simulate` returned them)."""
        if name.startswith("__") or name == "result":
            raise AttributeError(name)
        return getattr(self.result, name)

    # ---------------------------------------------------------------------------------------------- signals
    @property
    def is_chain(self) -> bool:
        return self.engine.startswith("chain")

    @property
    def is_vehicle(self) -> bool:
        return self.engine.startswith("vehicle")

    @property
    def is_vehicle_chain(self) -> bool:
        """The chain at every corner (:class:`~regensus.harvesting.corners_chain.VehicleChainResult`): each
        corner's signals are its chain's (one record row each), named with the corner's suffix."""
        return self.engine == "vehicle-chain"

    @property
    def time_s(self) -> np.ndarray:
        """Sample times [s] (the chain: one per PWM period or record row)."""
        r = self.result
        if self.is_vehicle_chain:
            return next(iter(r.corners.values())).signals["t_s"]
        return r.signals["t_s"] if self.is_chain else r.time_s

    @property
    def road(self) -> str:
        """The road's one-line description (the chain: the drive's and the reference's)."""
        r = self.result
        return r.description if self.is_chain or self.is_vehicle_chain else r.road

    def __getitem__(self, name: str) -> np.ndarray:
        """One signal ``(N,)`` by name (the engine's names; a vehicle's per corner end in ``_<corner>``)."""
        if self.is_chain:
            return self.result.signals[name]
        if self.is_vehicle_chain:
            base, _, corner = name.rpartition("_")
            if corner not in self.result.corners or base not in self.result.corners[corner].signals:
                raise KeyError(name)
            return self.result.corners[corner].signals[base]
        return self.result[name]

    @property
    def output_names(self) -> tuple[str, ...]:
        """The names :meth:`__getitem__` and :attr:`outputs` give."""
        r = self.result
        if self.is_chain:
            return tuple(r.signals)
        if self.is_vehicle_chain:
            return tuple(f"{n}_{c}" for c, h in r.corners.items() for n in h.signals if n != "t_s")
        if self.is_vehicle:
            return (*r.state_names, *r.output_units, *(f"power_motor_{c}" for c in r.corners))
        from regensus.mechanics.quarter_car import OUTPUTS, STATES

        return (*STATES, *OUTPUTS, "power_motor_w")

    @cached_property
    def outputs(self) -> dict[str, np.ndarray]:
        """Every signal by name (formed on first access: a vehicle's outputs are one matrix product)."""
        return {n: self[n] for n in self.output_names}

    def corner(self, name: str) -> dict[str, np.ndarray]:
        """The signals of one corner, keyed without the corner's suffix (the quarter car: ``"qc"``, all)."""
        if name not in self.corners:
            from regensus.errors import SettingsError

            raise SettingsError(f"unknown corner {name!r}; corners: {', '.join(self.corners)}")
        if not self.is_vehicle:
            return self.outputs
        if self.is_vehicle_chain:
            return dict(self.result.corners[name].signals)
        tail = f"_{name}"
        out = {"road": self.result.road_m[:, self.corners.index(name)]}
        out.update({n[: -len(tail)]: self[n] for n in self.output_names if n.endswith(tail)})
        return out

    @property
    def ledger(self) -> dict[str, float]:
        """The energy ledger [J] as a mapping (the vehicle's: totals and per corner, :meth:`to_dict`)."""
        r = self.result
        if self.is_chain or self.is_vehicle_chain:
            return dict(r.ledger)
        return (r.ledger if self.is_vehicle else r.energy).to_dict()

    @property
    def energy_relative_residual(self) -> float:
        """The ledger's relative residual [-] (every engine's, closed per run)."""
        r = self.result
        if self.is_chain or self.is_vehicle_chain:
            return float(r.ledger["relative_residual"])
        return float((r.ledger if self.is_vehicle else r.energy).relative_residual)

    # ---------------------------------------------------------------------------------------------- outputs
    def to_dataframe(self):
        """One row per sample, unit-suffixed columns (the engine's own table; the chain at every corner: each
        corner's chain table, its columns suffixed with the corner)."""
        if self.is_vehicle_chain:
            import pandas as pd

            frames = [h.to_dataframe() for h in self.result.corners.values()]
            out = {"time_s": frames[0]["time_s"]}
            for c, df in zip(self.result.corners, frames, strict=True):
                out.update({f"{k}_{c}": df[k] for k in df.columns if k != "time_s"})
            return pd.DataFrame(out)
        return self.result.to_dataframe()

    @property
    def stem(self) -> str:
        """The file stem of the time series and figure the CLI writes (``harvest`` for the chain)."""
        return "harvest" if self.is_chain or self.is_vehicle_chain else "simulation"

    def plot(self, axes=None):
        """Plot the run's main signals on ``axes`` (new ones when None) and return them: the quarter car's body
        acceleration, tire deflection and stroke (3 axes), the chain's 4 (:func:`~regensus.plotting.plot_harvest`),
        a vehicle's heave acceleration and each corner's stroke and tire load (3 axes, a line per corner)."""
        from regensus.plotting import new_figure

        n = 4 if self.is_chain else 3
        if axes is None:
            _, ax = new_figure(n, 1, figsize=(9, 8 if self.is_chain else 6), sharex=True)
            axes = ax[:, 0]
        if self.is_chain:
            from regensus.plotting import plot_harvest

            plot_harvest(self.result, axes=axes)
        elif self.is_vehicle_chain:  # each corner's generator and stored power, and its stroke
            t = self.time_s
            for c, h in self.result.corners.items():
                axes[0].plot(t, h.signals["p_gen"], label=c)
                axes[1].plot(t, h.signals["p_stored"], label=c)
                axes[2].plot(t, h.signals["stroke"], label=c)
            axes[0].set_ylabel("generator power [W]")
            axes[1].set_ylabel("stored power [W]")
            axes[2].set_ylabel("stroke [m]")
            axes[0].legend(loc="upper right")
            axes[-1].set_xlabel("time [s]")
        elif self.is_vehicle:
            t = self.time_s
            axes[0].plot(t, self["heave_acceleration"])
            axes[0].set_ylabel("heave acceleration [m/s²]")
            for c in self.corners:
                axes[1].plot(t, self[f"suspension_stroke_{c}"], label=c)
                axes[2].plot(t, self[f"tire_load_{c}"], label=c)
            axes[1].set_ylabel("stroke [m]")
            axes[2].set_ylabel("tire load [N]")
            axes[1].legend(loc="upper right")
            axes[-1].set_xlabel("time [s]")
        else:
            self.result.plot(axes=axes)
        return axes

    def figure(self):
        """A new figure of :meth:`plot`: what the CLI saves with ``--output`` beside the time series (a vehicle's:
        its heave and each corner's stroke and tire load; the chain at every corner: each corner's generator and
        stored power and its stroke)."""
        return self.plot()[0].figure

    @property
    def title(self) -> str:
        """The heading of the CLI's human tables."""
        label = self.label
        if self.is_chain:
            return f"{label}: harvesting chain ({self.result.fidelity})"
        if self.is_vehicle:
            chain = ", harvesting chain (averaged) at every corner" if self.is_vehicle_chain else ""
            return f"{label} ({self.result.model} car{chain}): {self.info['road']}"
        law = self.info.get("law")
        if law is not None:
            return f"{label}, {law.describe()}: {self.road}"
        return f"{label}: {self.road}"

    def summary(self) -> dict[str, Any]:
        """The run's numbers: the keys ``regensus simulate --json`` prints (without its ``warnings``, which the
        CLI adds; a semi-active ``max-harvest`` run's machine keys are added by
        :func:`regensus.studies.law_study.machine_summary`)."""
        r = self.result
        data: dict[str, Any]
        if self.is_chain:
            data = {"preset": self.label, "description": r.description, **r.summary()}
            machine = self.info.get("machine")
            if machine is not None:
                data.update(
                    {"machine": machine.source, "c_short_circuit_ns_m": machine.c_sc, "c_matched_ns_m": machine.c_match}
                )
            return data
        if self.is_vehicle_chain:  # totals and each corner's chain (one EMD's) at the battery
            return {
                "preset": self.label,
                "road": self.info["road"],
                "wheelbase_delay_s": self.info["wheelbase_delay_s"],
                "duration_s": float(r.duration_s),
                **r.summary(),
            }
        if self.is_vehicle:  # the vehicle engines' results give summary(), time_s, model and the body's heave
            return {
                "preset": self.label,
                "model": r.model,
                "road": self.info["road"],
                "wheelbase_delay_s": self.info["wheelbase_delay_s"],
                **r.summary(),
                "body_acceleration_wk_rms": comfort_wk(r.time_s, r["heave_acceleration"]),
            }
        data = {
            "road": r.road,
            "duration_s": self.info["duration_s"],
            "samples": int(r.time_s.size),
            "body_acceleration_rms": r.rms("body_acceleration"),
            "tire_deflection_rms": r.rms("tire_deflection"),
            "suspension_stroke_rms": r.rms("suspension_stroke"),
            "tire_load_rms": r.rms("tire_load"),
            "power_motor_mean_w": r.mean_power_motor_w,
            "c_t_used_ns_per_m": r.c_t,
            "energy": r.energy.to_dict(),
            "energy_residual_j": r.energy.residual_j,
            "body_acceleration_wk_rms": comfort_wk(r.time_s, r["body_acceleration"]),
        }
        if self.engine == "tire-network":
            fit = r.fit
            data["c_t_used_ns_per_m"] = None  # no single c_t: the network realises the law over its band
            data["tire_network"] = {
                "band_hz": list(self.info["band_hz"]),
                "n_branches": fit.n_branches,
                "max_relative_error": fit.max_relative_error,
                "c0_ns_m": fit.c0,
                "k_t_parallel_n_m": r.k_t_parallel,
            }
        if self.engine == "semi-active":
            data = {"preset": self.label, "model": "semi-active quarter car (ideal EMD)", **data}
            data.update({k: json_number(v) for k, v in r.semiactive_summary().items()})
            data.update({"integrator_steps": r.steps, "rejected_steps": r.rejected_steps})
        return data


def json_number(v):
    """``v`` as a plain Python float when it is a numpy number (bools and strings as they are)."""
    return float(v) if isinstance(v, np.floating) else v


def comfort_wk(time_s, acceleration) -> float | None:
    """ISO 2631-1 Wk-weighted RMS [m/s²] of a body acceleration record (theory §9.4); None below the
    weighting's least sample rate (200 Hz), where the digital filter would fold its band."""
    from regensus.analysis.comfort import MIN_SAMPLE_RATE_HZ, weighted_rms

    if (time_s.size - 1) / (time_s[-1] - time_s[0]) < MIN_SAMPLE_RATE_HZ:
        return None
    return float(weighted_rms(time_s, acceleration, "Wk"))
