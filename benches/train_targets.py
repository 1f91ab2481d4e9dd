"""The training targets of issue 7 on the default sweep: trains the 60-10-10 sin δ, cos δ and ω
nets on the learning split, fed the thesis's polar phasors (``thesis-60-10-10``) and the same
phasors in rectangular form (``thesis-60-10-10-rect``), and our one-net estimator
(``multi-rect-90-32-32``), two nets at once by default, and prints
the test-split figures beside the thesis's and the classical baseline's, with the wall times of
loading + table building and of training.

    .venv/bin/python benches/train_targets.py dataset.mcap [--jobs 2] [--experiment NAME]

Targets: rotor-angle RMSE ≤ 1° (wrap-aware), ω error std ≤ 5e-4 pu (thesis: 3.73° and
1.69e-3 pu, Tables 5.18-5.20), loading and the 90-input table < 2 s, training < 5 minutes on 2
cores. Wall times depend on what else runs on the machine; the script prints the load average.
"""

from __future__ import annotations

import argparse
import os
import time

from rotorest import experiments
from rotorest.dataset import Dataset

THESIS_DELTA_DEG = 3.73
THESIS_OMEGA_STD_PU = 1.69e-3
TARGET_DELTA_DEG = 1.0
TARGET_OMEGA_STD_PU = 5e-4
# The thesis's 60-10-10 nets on its polar inputs, the same nets on rectangular ones, and our
# best estimator (one 90-32-32 net for the three outputs, rectangular inputs).
DEFAULT_EXPERIMENTS = ("thesis-60-10-10", "thesis-60-10-10-rect", "multi-rect-90-32-32")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dataset", help="the default sweep's MCAP (rotorgen sweep)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads per net")
    parser.add_argument("--jobs", type=int, default=2, help="nets trained at once (processes)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--optimizer", default=None, help="override the experiments' optimizer")
    parser.add_argument("--max-epochs", type=int, default=None, help="cap the training epochs")
    parser.add_argument(
        "--experiment",
        action="append",
        help=f"experiment with sin δ, cos δ and ω nets (repeatable; default {DEFAULT_EXPERIMENTS})",
    )
    args = parser.parse_args()

    t0 = time.perf_counter()
    ds = Dataset(args.dataset)
    load_s = time.perf_counter() - t0
    t1 = time.perf_counter()
    table = ds.rows(lags=(0, 1, 2), targets=("delta_rad", "omega_pu", "delta_rad@t+1"))
    table_s = time.perf_counter() - t1
    print(f"dataset: {len(ds.scenarios)} scenarios; 90-input table {table.x.shape}")
    print(f"loading {load_s:.2f} s + 90-input table {table_s:.2f} s = {load_s + table_s:.2f} s")

    options = experiments.RunOptions(
        seed=args.seed,
        threads=args.threads,
        device="cpu",
        optimizer=args.optimizer,
        max_epochs=args.max_epochs,
        jobs=args.jobs,
    )
    names = args.experiment or list(DEFAULT_EXPERIMENTS)
    runs, wall = {}, {}
    for name in names:
        t2 = time.perf_counter()
        runs[name] = experiments.run(ds, experiments.get(name), None, options)
        wall[name] = time.perf_counter() - t2
        for n, net in runs[name]["nets"].items():
            fit = net["fit"]
            print(
                f"  {name}/{n}: {fit['optimizer']} {fit['epochs']} epochs ({fit['stop_reason']}), "
                f"best epoch {fit['best_epoch']}, {fit['seconds']:.1f} s"
            )
    first = runs[names[0]]
    rows = first["rows"]
    base = first["baseline"]["test"]
    print(f"rows: train {rows['train']}, validation {rows['val']}, test {rows['test']}")
    print()
    w = max(12, *(len(n) for n in names))
    head = "".join(f" {n:>{w}}" for n in names)
    print(f"{'test split':26}{head} {'target':>9} {'thesis':>9} {'classical':>9}")

    def line(label: str, cells: list[str], target: str, thesis: str, classical: str) -> None:
        body = "".join(f" {c:>{w}}" for c in cells)
        print(f"{label:26}{body} {target:>9} {thesis:>9} {classical:>9}")

    q = {n: r["quantities"] for n, r in runs.items()}
    line(
        "rotor angle RMSE (deg)",
        [f"{q[n]['delta_deg']['test']['rmse']:.3f}" for n in names],
        f"{TARGET_DELTA_DEG:.3f}",
        f"{THESIS_DELTA_DEG:.3f}",
        f"{base['delta_deg']['rmse']:.3f}",
    )
    line(
        "omega error std (pu)",
        [f"{q[n]['omega_pu']['test']['std']:.2e}" for n in names],
        f"{TARGET_OMEGA_STD_PU:.1e}",
        f"{THESIS_OMEGA_STD_PU:.2e}",
        f"{base['omega_pu']['std']:.2e}",
    )
    line(
        "rotor angle min/max (deg)",
        [
            f"{q[n]['delta_deg']['test']['min']:.1f}/{q[n]['delta_deg']['test']['max']:.1f}"
            for n in names
        ],
        "",
        "",
        f"{base['delta_deg']['min']:.1f}/{base['delta_deg']['max']:.1f}",
    )
    line(
        "omega min/max (1e-3 pu)",
        [
            "{:.1f}/{:.1f}".format(*(q[n]["omega_pu"]["test"][k] * 1e3 for k in ("min", "max")))
            for n in names
        ],
        "",
        "",
        f"{base['omega_pu']['min'] * 1e3:.1f}/{base['omega_pu']['max'] * 1e3:.1f}",
    )
    line("training wall time (s)", [f"{wall[n]:.1f}" for n in names], "300", "", "")
    print(f"(wall time: the three nets, {args.jobs} at once, tables and evaluation included)")
    print(
        f"load average: {' '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} cores"
    )


if __name__ == "__main__":
    main()
