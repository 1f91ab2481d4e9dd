"""A Markdown report of a training run, with tables like the thesis's and PNG figures.

``python -m rotorest.report RUN_DIR`` reads every ``RUN_DIR/<experiment>/metrics.json`` and
``predictions.npz`` written by ``python -m rotorest.train`` and writes ``RUN_DIR/report.md``:
per experiment the test (and learning) statistics of every quantity beside the thesis's published
figures (quoted with their table numbers) and the classical baseline (eq. 1.1-1.2) on the same
test scenarios, and figures of true against estimated δ and ω for a stable, an unstable and a
single-phase test scenario, plus a scatter of all test samples. Needs matplotlib.
"""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

STATS = ("mse_scaled", "rmse", "correlation", "min", "max", "mean", "std")
HEADERS = ("MSE (scaled)", "RMSE", "r", "min", "max", "mean", "std")
UNITS = {"delta_deg": "°", "delta_deg@t+1": "°", "omega_pu": "pu", "omega_pu@t+1": "pu"}


class ReportError(RuntimeError):
    """A run directory the report cannot use, or matplotlib missing."""


def _pyplot() -> Any:
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise ReportError(
            "rotorest.report needs matplotlib for its figures: pip install 'rotorest[train]' "
            f"or pip install matplotlib ({e})"
        ) from None
    return plt


def _fmt(v: Any) -> str:
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "—"
    v = float(v)
    if v == 0.0:
        return "0"
    if 1e-2 <= abs(v) < 1e4:
        return f"{v:.4g}"
    return f"{v:.3e}"


def load_run(run_dir: str | os.PathLike[str]) -> list[dict[str, Any]]:
    """The metrics of every experiment in ``run_dir``, by name."""
    if not os.path.isdir(run_dir):
        raise ReportError(f"run directory '{run_dir}' does not exist")
    found = []
    for name in sorted(os.listdir(run_dir)):
        path = os.path.join(run_dir, name, "metrics.json")
        if os.path.isfile(path):
            with open(path) as f:
                m = json.load(f)
            m["_dir"] = os.path.join(run_dir, name)
            found.append(m)
    if not found:
        raise ReportError(f"'{run_dir}' holds no <experiment>/metrics.json (run rotorest.train)")
    return found


def _table(m: dict[str, Any]) -> list[str]:
    lines = [
        "| quantity | set | " + " | ".join(HEADERS) + " |",
        "|---|---|" + "---|" * len(HEADERS),
    ]
    thesis = m["thesis"]["figures"]
    tables = ", ".join(m["thesis"]["tables"])
    for q, parts in m["quantities"].items():
        unit = UNITS.get(q, "")
        label = f"{q} ({unit})" if unit else q
        for part in ("learn", "test"):
            if part in parts:
                s = parts[part]
                cells = " | ".join(_fmt(s.get(k)) for k in STATS)
                lines.append(f"| {label} | {part} | {cells} |")
        quoted = {k: thesis.get(f"{q}.test.{k}") for k in STATS}
        if any(v is not None for v in quoted.values()):
            cells = " | ".join(_fmt(quoted[k]) for k in STATS)
            lines.append(f"| {label} | thesis test (Table {tables}) | {cells} |")
    for q, s in m["baseline"]["test"].items():
        cells = " | ".join(_fmt(s.get(k)) for k in STATS)
        lines.append(f"| {q} | classical eq. 1.1-1.2, test | {cells} |")
    return lines


def _unwrapped_estimate_deg(est_rad: np.ndarray, true_rad: np.ndarray) -> np.ndarray:
    from rotorest.metrics import angle_error_deg

    return np.degrees(true_rad) + angle_error_deg(est_rad, true_rad)


def _pick(p: Any) -> list[tuple[str, int]]:
    """A stable three-phase, an unstable and a single-phase test scenario (those present)."""
    picks = []
    scen, stable, fault = p["scenario"], p["stable"], p["fault_type"]
    for label, mask in (
        ("stable", stable & (fault == "3ph")),
        ("unstable", ~stable),
        ("single-phase", fault == "1ph"),
    ):
        if np.any(mask):
            # The longest-cleared scenario of its kind: the most demanding one.
            cands = np.unique(scen[mask])
            dur = {int(s): float(p["fault_duration_s"][scen == s][0]) for s in cands}
            picks.append((label, max(dur, key=lambda s: dur[s])))
    return picks


def _figures(m: dict[str, Any], plt: Any) -> list[str]:
    path = os.path.join(m["_dir"], "predictions.npz")
    if not os.path.isfile(path):
        return []
    p = dict(np.load(path))
    series = []
    if "est:delta_rad" in p and "true:delta_rad" in p:
        series.append(("δ (deg)", "delta_rad", True))
    for q in ("omega_pu", "omega_pu@t+1"):
        if f"est:{q}" in p:
            series.append((f"{q} (pu)", q, False))
    if not series:
        return []
    out = []
    picks = _pick(p)
    fig, axes = plt.subplots(
        len(series),
        max(len(picks), 1),
        figsize=(4 * max(len(picks), 1), 2.8 * len(series)),
        squeeze=False,
    )
    for j, (label, scenario) in enumerate(picks):
        rows = p["scenario"] == scenario
        t = p["time_s"][rows]
        for i, (ylabel, q, angle) in enumerate(series):
            ax = axes[i][j]
            true, est = p[f"true:{q}"][rows], p[f"est:{q}"][rows]
            if angle:
                est = _unwrapped_estimate_deg(est, true)
                true = np.degrees(true)
            ax.plot(t, true, "k-", label="true")
            ax.plot(t, est, "r--", label="estimated")
            ax.set_title(f"{label}: scenario {scenario}", fontsize=9)
            ax.set_xlabel("t (s)")
            ax.set_ylabel(ylabel)
            ax.legend(fontsize=7)
    fig.tight_layout()
    name = f"{m['experiment']}-trajectories.png"
    fig.savefig(os.path.join(os.path.dirname(m["_dir"]), name), dpi=100)
    plt.close(fig)
    out.append(f"![{m['experiment']}: true and estimated trajectories]({name})")

    fig, axes = plt.subplots(1, len(series), figsize=(4 * len(series), 3.6), squeeze=False)
    for i, (ylabel, q, angle) in enumerate(series):
        true, est = p[f"true:{q}"], p[f"est:{q}"]
        if angle:
            # On the circle: both wrapped to (-180, 180], as the thesis's scatter plots.
            from rotorest.metrics import wrap_rad

            true, est = np.degrees(wrap_rad(true)), np.degrees(wrap_rad(est))
        ax = axes[0][i]
        ax.plot(true, est, ".", ms=1, alpha=0.3)
        lo, hi = float(np.min(true)), float(np.max(true))
        ax.plot([lo, hi], [lo, hi], "k-", lw=0.8)
        ax.set_xlabel(f"true {ylabel}")
        ax.set_ylabel(f"estimated {ylabel}")
    fig.tight_layout()
    name = f"{m['experiment']}-scatter.png"
    fig.savefig(os.path.join(os.path.dirname(m["_dir"]), name), dpi=100)
    plt.close(fig)
    out.append(f"![{m['experiment']}: all test samples]({name})")
    return out


def write_report(run_dir: str | os.PathLike[str]) -> str:
    """Writes ``run_dir/report.md`` (and its PNGs) and returns its path."""
    plt = _pyplot()
    runs = load_run(run_dir)
    lines = [
        "# Training report",
        "",
        "Angles in degrees with the error taken modulo 360° (wrap-aware); ω in per unit; MSE "
        "(scaled) is on targets scaled to [-1, 1], as the thesis's tables report it. The thesis's "
        "figures are quoted from the tables named; '—' where it gives none. The classical baseline "
        "is eq. 1.1-1.2 on the same test scenarios (X' with the step-up transformer; constant "
        "angle offset fitted on the learning set, the uncorrected figures as `delta_deg_raw`).",
        "",
    ]
    for m in runs:
        fits = ", ".join(
            f"{n} {'-'.join(map(str, i['widths']))}: {i['fit']['optimizer']}, "
            f"{i['fit']['epochs']} epochs ({i['fit']['stop_reason']}), {i['fit']['seconds']:.1f} s"
            for n, i in m["nets"].items()
        )
        lines += [
            f"## {m['experiment']}",
            "",
            f"{m['description']}. Scenarios: "
            + ", ".join(f"{k} {v}" for k, v in m["scenarios"].items())
            + f". Nets: {fits}.",
            "",
            *_table(m),
            "",
            *_figures(m, plt),
            "",
        ]
    path = os.path.join(run_dir, "report.md")
    with open(path, "w") as f:
        f.write("\n".join(lines))
    return path


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if len(args) != 1 or args[0].startswith("-"):
        print("usage: python -m rotorest.report RUN_DIR", file=sys.stderr)
        return 2
    try:
        print(write_report(args[0]))
    except ReportError as e:
        print(f"rotorest.report: {e}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
