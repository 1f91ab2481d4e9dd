"""The Kalman dynamic state estimators (:mod:`rotorest.baselines.kalman`) on a dataset's test
split, beside the classical model and, if given, a trained net's figures.

``python -m rotorest.experiments.kalman --dataset D.mcap`` runs the EKF and UKF (two-axis and
subtransient models) on the test scenarios of ``Dataset.split(seed)`` — the nets' test split —
and prints one markdown table: δ RMSE and worst error (deg), ω error sd and worst (pu), runs
diverged, and the mean cost of one report (µs, one scenario at a time, as a relay would run
it). Errors are on the rows the nets are judged on (reports 2 … end: the nets read t - 2), δ
against the plant's centre of inertia, wrap-aware. Every filter runs from each scenario's first
report (its steady state): the report at t = 0 sets Efd, Pm and the initial state, as the
nets' inputs at t - 2 see it for their first row.

The noise is the dataset's own (``grid["pmu"]["noise"]``, plus ``--noise-pu`` to evaluate on the
thesis's ±0.02 pu, added to the reports from each scenario's seed as
:meth:`~rotorest.dataset.Dataset.with_pmu_noise` does for the nets), and the filters' R is set
from it, never from the test errors.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from rotorest import metrics
from rotorest.baselines import kalman
from rotorest.baselines.classical import positive_sequence
from rotorest.experiments.pipeline import classical_baseline, pmu_signals, select_scenarios, split

#: First row judged: the nets read reports t, t-1, t-2.
FIRST_ROW = 2
MODELS = {"two-axis": False, "subtransient": True}


@dataclass
class KalmanResult:
    """One filter on a set of scenarios: the statistics and, per scenario, its estimates."""

    name: str
    stats: dict[str, Any]
    scenarios: list[int] = field(default_factory=list)
    delta_rad: list[np.ndarray] = field(default_factory=list)
    omega_pu: list[np.ndarray] = field(default_factory=list)


def plant_phasors(
    ds: Any, scenario: int, voltage: str, currents: Sequence[str]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One scenario's positive-sequence bus voltage and plant current (the sum of the currents
    leaving the PMU bus), pu of the system base in the PMU's frame, with the per-signal
    magnitudes the noise model scales with: ``(v, i, |v|, |i_k|)``."""
    pmu = ds.table("pmu")
    rows = pmu.scenario(scenario)
    col = {c: k for k, c in enumerate(pmu.columns)}

    def pos(signal: str) -> np.ndarray:
        mag = rows[:, [col[f"{signal}_{p}_mag_pu"] for p in "abc"]]
        ang = rows[:, [col[f"{signal}_{p}_ang_rad"] for p in "abc"]]
        return positive_sequence(mag, ang)

    v = pos(voltage)
    parts = [pos(c) for c in currents]
    return v, sum(parts), np.abs(v), np.stack([np.abs(p) for p in parts], axis=1)


def dataset_noise(ds: Any) -> kalman.PmuNoise:
    """The PMU noise the dataset's sweep put on its reports (``[pmu.noise]``)."""
    noise = (ds.grid.get("pmu") or {}).get("noise") or {}
    return kalman.PmuNoise(
        magnitude_uniform_pu=float(noise.get("magnitude_uniform_pu", 0.0)),
        angle_uniform_rad=float(noise.get("angle_uniform_rad", 0.0)),
    )


def run_filter(
    ds: Any,
    scenarios: np.ndarray,
    kind: str,
    machine: kalman.TwoAxisMachine,
    noise: kalman.PmuNoise,
    dt_s: float,
    divergence_deg: float = 90.0,
) -> KalmanResult:
    """``kind`` ("ekf" or "ukf") over each scenario; statistics on rows ``FIRST_ROW …``."""
    voltage, currents = pmu_signals(ds)
    truth = ds.table("truth")
    d_col, w_col = truth.columns.index("delta_coi_rad"), truth.columns.index("omega_coi_pu")
    name = f"{kind}-{'subtransient' if machine.subtransient else 'two-axis'}"
    out = KalmanResult(name=name, stats={})
    d_err, w_err, d_true, w_true = [], [], [], []
    diverged, cost_us, reports = [], 0.0, 0
    for s in scenarios:
        v, i, v_mag, i_mags = plant_phasors(ds, int(s), voltage, currents)
        vm, im = machine.from_pmu(v, i)
        t_rows = truth.scenario(int(s))
        delta, omega = t_rows[:, d_col], t_rows[:, w_col]
        run = kalman.FILTERS[kind](machine, dt_s, noise).run(
            vm, im, v_mag, i_mags, truth_delta_rad=delta, divergence_deg=divergence_deg
        )
        cost_us += run.us_per_report * len(v)
        reports += len(v)
        if run.diverged_at is not None:
            diverged.append(int(s))
        out.scenarios.append(int(s))
        out.delta_rad.append(run.delta_rad)
        out.omega_pu.append(run.omega_pu)
        d_err.append(metrics.angle_error_deg(run.delta_rad[FIRST_ROW:], delta[FIRST_ROW:]))
        w_err.append(run.omega_pu[FIRST_ROW:] - omega[FIRST_ROW:])
        d_true.append(np.degrees(delta[FIRST_ROW:]))
        w_true.append(omega[FIRST_ROW:])
    de, dt_deg = np.concatenate(d_err), np.concatenate(d_true)
    we, wt = np.concatenate(w_err), np.concatenate(w_true)
    out.stats = {
        "delta_deg": metrics.error_stats(de, dt_deg + de, dt_deg).as_dict(),
        "omega_pu": metrics.error_stats(we, wt + we, wt).as_dict(),
        "by_group": _by_group(ds, scenarios, d_err, w_err),
        "diverged": len(diverged),
        "diverged_scenarios": diverged,
        "scenarios": len(scenarios),
        "us_per_report": cost_us / max(reports, 1),
    }
    return out


def _by_group(
    ds: Any, scenarios: np.ndarray, d_err: list[np.ndarray], w_err: list[np.ndarray]
) -> dict[str, dict[str, float]]:
    """δ RMSE (deg) and ω error sd (pu) per fault type and per stable / unstable scenario."""
    sc = ds.scenarios
    keys = {
        **{f"fault {f}": sc.fault_type[scenarios] == f for f in np.unique(sc.fault_type)},
        "stable": np.asarray(sc.stable[scenarios], dtype=bool),
        "unstable": ~np.asarray(sc.stable[scenarios], dtype=bool),
    }
    out = {}
    for name, mask in keys.items():
        if np.any(mask):
            d = np.concatenate([e for e, m in zip(d_err, mask, strict=True) if m])
            w = np.concatenate([e for e, m in zip(w_err, mask, strict=True) if m])
            out[name] = {
                "scenarios": int(mask.sum()),
                "delta_rmse_deg": float(np.sqrt(np.mean(d**2))),
                "omega_std_pu": float(np.std(w)),
            }
    return out


def evaluate(
    ds: Any,
    seed: int = 0,
    filters: Sequence[str] = ("ekf", "ukf"),
    models: Sequence[str] = ("two-axis", "subtransient"),
    max_scenarios: int | None = None,
    noise_pu: float = 0.0,
    log: Any = None,
    jobs: int = 1,
) -> dict[str, Any]:
    """The filters and the classical model on the test split of ``ds`` (``Dataset``): a dict
    of statistics per estimator (``"classical"``, ``"ekf-two-axis"``, …). ``max_scenarios``
    takes the first ones of the test split (for a quick look; the figures say how many).
    ``jobs``: filters run at once, each in its own process (the cost per report is then
    measured with the cores shared)."""
    say = log or (lambda _msg: None)
    if noise_pu > 0.0:
        ds = ds.with_pmu_noise(magnitude_uniform_pu=noise_pu)
    train, val, test = (select_scenarios(ds, part, None) for part in split(ds, seed))
    if max_scenarios is not None:
        test = test[:max_scenarios]
    if not len(test):
        raise ValueError("no test scenario in the dataset")
    case = ds.grid.get("case")
    if case is None:
        raise ValueError("the dataset's grid names no case: the filters need its machine data")
    rate_hz = float((ds.grid.get("pmu") or {}).get("report_rate_hz", 60.0))
    noise = dataset_noise(ds)
    if noise_pu > 0.0:
        noise = replace(noise, magnitude_uniform_pu=noise.magnitude_uniform_pu + noise_pu)
    result: dict[str, Any] = {
        "dataset": {"case": case, "seed": seed, "test_scenarios": len(test)},
        "noise": {
            "magnitude_uniform_pu": noise.magnitude_uniform_pu,
            "angle_uniform_rad": noise.angle_uniform_rad,
            "tve": noise.tve,
        },
        "estimators": {},
    }
    learn = np.sort(np.concatenate([train, val]))
    base, _ = classical_baseline(ds, learn, test)
    result["estimators"]["classical"] = base["test"]
    combos = [(kind, model) for model in models for kind in filters]
    args = [(case, test, k, m, noise, 1.0 / rate_hz) for k, m in combos]
    if jobs > 1 and len(combos) > 1 and getattr(ds, "path", None):
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        # Each worker reads the file itself (a Dataset is not sent between processes).
        ctx = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(min(jobs, len(combos)), mp_context=ctx) as pool:
            futures = [pool.submit(_combo_from_file, ds.path, noise_pu, *a) for a in args]
            done = [f.result() for f in futures]
    else:
        done = [_combo(ds, *a) for a in args]
    for name, stats, seconds in done:
        result["estimators"][name] = stats
        say(f"{name}: {len(test)} scenarios in {seconds:.1f} s")
    return result


def _combo(ds: Any, case: str, test: np.ndarray, kind: str, model: str, noise: Any, dt_s: float):
    """(name, statistics, seconds) of one filter on one model."""
    t0 = time.perf_counter()
    machine = kalman.plant_machine(case, subtransient=MODELS[model])
    r = run_filter(ds, test, kind, machine, noise, dt_s)
    return r.name, r.stats, time.perf_counter() - t0


def _combo_from_file(path: str, noise_pu: float, *args: Any):
    from rotorest.dataset import Dataset

    ds = Dataset(path)
    if noise_pu > 0.0:
        ds = ds.with_pmu_noise(magnitude_uniform_pu=noise_pu)
    return _combo(ds, *args)


def markdown(result: dict[str, Any], nets: dict[str, dict[str, Any]] | None = None) -> str:
    """The table of :func:`evaluate`'s result; ``nets``: name → a net run's ``metrics.json``
    quantities (``delta_deg`` / ``omega_pu`` … ``test``) to put beside."""
    rows = [
        "| estimator | δ RMSE (deg) | δ worst (deg) | ω sd (pu) | ω worst (pu) | diverged "
        "| µs / report |",
        "|---|---|---|---|---|---|---|",
    ]

    def worst(s: dict[str, float]) -> float:
        return max(abs(s["min"]), abs(s["max"]))

    for name, s in result["estimators"].items():
        d, w = s["delta_deg"], s["omega_pu"]
        div = f"{s['diverged']} / {s['scenarios']}" if "diverged" in s else "—"
        cost = f"{s['us_per_report']:.0f}" if "us_per_report" in s else "—"
        label = "classical eq. 1.1-1.2" if name == "classical" else name
        rows.append(
            f"| {label} | {d['rmse']:.2f} | {worst(d):.1f} | {w['std']:.2e} "
            f"| {worst(w):.2e} | {div} | {cost} |"
        )
    for name, q in (nets or {}).items():
        d = q.get("delta_deg@t+1", q.get("delta_deg"))["test"]
        w = q.get("omega_pu@t+1", q.get("omega_pu"))["test"]
        rows.append(
            f"| net {name} | {d['rmse']:.2f} | {worst(d):.1f} | {w['std']:.2e} "
            f"| {worst(w):.2e} | — | — |"
        )
    return "\n".join(rows)


def main(argv: Sequence[str] | None = None) -> int:
    """Kalman DSE baselines on a dataset's test split (the nets' split)."""
    from rotorest.dataset import Dataset

    p = argparse.ArgumentParser(
        prog="python -m rotorest.experiments.kalman", description=main.__doc__
    )
    p.add_argument("--dataset", required=True)
    p.add_argument("--seed", type=int, default=0, help="the split's seed (the nets' default: 0)")
    p.add_argument("--filters", default="ekf,ukf")
    p.add_argument("--models", default="two-axis,subtransient")
    p.add_argument("--max-scenarios", type=int, default=None)
    p.add_argument("--noise-pu", type=float, default=0.0, help="uniform magnitude noise added")
    p.add_argument("--net", action="append", default=[], metavar="NAME=RUN/metrics.json")
    p.add_argument("--json", default=None, help="also write the result here")
    p.add_argument("--jobs", type=int, default=1, help="filters run at once, one process each")
    a = p.parse_args(argv)
    models = a.models.split(",")
    unknown = [m for m in models if m not in MODELS] + [
        f for f in a.filters.split(",") if f not in kalman.FILTERS
    ]
    if unknown:
        print(
            f"unknown model or filter {unknown}: models {list(MODELS)}, filters "
            f"{list(kalman.FILTERS)}",
            file=sys.stderr,
        )
        return 2
    nets = {}
    for spec in a.net:
        name, _, path = spec.partition("=")
        with open(path) as f:
            nets[name] = json.load(f)["quantities"]
    result = evaluate(
        Dataset(a.dataset),
        a.seed,
        a.filters.split(","),
        models,
        a.max_scenarios,
        a.noise_pu,
        log=lambda m: print(m, file=sys.stderr),
        jobs=a.jobs,
    )
    if a.json:
        with open(a.json, "w") as f:
            json.dump(result, f, indent=1, default=float)
    print(markdown(result, nets))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
