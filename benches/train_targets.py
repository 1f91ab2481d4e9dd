"""The training targets of issue 7 on the default sweep: trains the 60-10-10 sin δ, cos δ and ω
nets (experiment ``thesis-60-10-10``, two at once by default) on the learning split and prints
the test-split figures beside the thesis's and the classical baseline's, with the wall times of
loading + table building and of training.

    .venv/bin/python benches/train_targets.py dataset.mcap [--jobs 2] [--seed 0]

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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("dataset", help="the default sweep's MCAP (rotorgen sweep)")
    parser.add_argument("--threads", type=int, default=1, help="torch threads per net")
    parser.add_argument("--jobs", type=int, default=2, help="nets trained at once (processes)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--optimizer", default=None, help="override the experiments' optimizer")
    parser.add_argument("--max-epochs", type=int, default=None, help="cap the training epochs")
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
    t2 = time.perf_counter()
    run = experiments.run(ds, experiments.get("thesis-60-10-10"), None, options)
    train_s = time.perf_counter() - t2
    for n, net in run["nets"].items():
        fit = net["fit"]
        print(
            f"  {n}: {fit['optimizer']} {fit['epochs']} epochs ({fit['stop_reason']}), "
            f"best epoch {fit['best_epoch']}, {fit['seconds']:.1f} s"
        )
    delta = run["quantities"]["delta_deg"]["test"]
    omega = run["quantities"]["omega_pu"]["test"]
    base = run["baseline"]["test"]
    rows = run["rows"]
    print(f"rows: train {rows['train']}, validation {rows['val']}, test {rows['test']}")
    print()
    print(f"{'test split':28} {'ours':>10} {'target':>10} {'thesis':>10} {'classical':>10}")
    print(
        f"{'rotor angle RMSE (deg)':28} {delta['rmse']:10.3f} {TARGET_DELTA_DEG:10.3f} "
        f"{THESIS_DELTA_DEG:10.3f} {base['delta_deg']['rmse']:10.3f}"
    )
    print(
        f"{'omega error std (pu)':28} {omega['std']:10.2e} {TARGET_OMEGA_STD_PU:10.2e} "
        f"{THESIS_OMEGA_STD_PU:10.2e} {base['omega_pu']['std']:10.2e}"
    )
    print(f"{'rotor angle error min/max':28} {delta['min']:.1f} / {delta['max']:.1f} deg")
    print(f"{'omega error min/max':28} {omega['min']:.2e} / {omega['max']:.2e} pu")
    print(
        f"training wall time (3 nets, {args.jobs} at once, with tables and evaluation): "
        f"{train_s:.1f} s (target < 300 s)"
    )
    print(
        f"load average: {' '.join(f'{v:.1f}' for v in os.getloadavg())} on {os.cpu_count()} cores"
    )


if __name__ == "__main__":
    main()
