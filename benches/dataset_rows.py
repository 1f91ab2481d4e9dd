"""Loading a sweep file and building the thesis's 90-input table (issue 7 target: under 2 s).

    python benches/dataset_rows.py [PATH] [--repeats 5]

PATH defaults to ``dataset.mcap`` (the default 2880-scenario sweep). Timed, best and
median of ``--repeats`` runs, in one process so the ratios hold on a busy machine:

* ``load``: ``Dataset(PATH)`` (the compiled loader; if this wheel has none yet, the same dict read
  with the official ``mcap`` package, and the line says so);
* ``rows 90``: ``ds.rows(lags=(0, 1, 2), targets=("sin_delta", "cos_delta", "omega_pu"))``, the
  90-input table of Table 5.12 at t, t-1, t-2 (first call includes pairing PMU and truth rows);
* ``rows 60 + t+1``: ``lags=(0, 2)`` with ``omega_pu@t+1`` too (the 60-input nets);
* ``rows 90 float32``: as ``rows 90`` with ``dtype=np.float32`` (what ``Rows.torch()`` shares);
* baselines: ``copy pmu``, one ``numpy`` copy of the whole PMU table (memory bandwidth), and
  ``alloc x``: allocating and filling an array the size of the 90-input x.

``rotorest.mlp`` (which imports torch, for the input names) is imported before timing; its import
time is printed separately.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from timing import timed  # benches/timing.py, beside this script

from rotorest import _rotorest
from rotorest.dataset import Dataset


def mcap_package_raw(path: Path) -> dict:
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "python"))
    from test_dataset import read_with_mcap

    return read_with_mcap(path)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("path", nargs="?", default="dataset.mcap", type=Path)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if not args.path.is_file():
        sys.exit(f"{args.path}: no such dataset (make one with `rotorgen sweep`)")

    t = time.perf_counter()
    import rotorest.mlp  # noqa: F401  (torch, for Rows.input_names)

    print(f"import rotorest.mlp (torch): {time.perf_counter() - t:.2f} s (not in the figures)")

    if hasattr(_rotorest, "load_dataset"):
        how = "compiled loader"

        def load():
            return Dataset(args.path)
    else:
        how = "official mcap package (this wheel has no load_dataset yet)"

        def load():
            return Dataset.from_raw(mcap_package_raw(args.path), str(args.path))

    # Load and first rows call together, fresh each time: the first call pairs PMU and truth
    # rows (cached after), so the target's figure is this pair.
    loads, firsts, totals = [], [], []
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        ds = load()
        t1 = time.perf_counter()
        rows = ds.rows(lags=(0, 1, 2))
        t2 = time.perf_counter()
        loads.append(t1 - t0)
        firsts.append(t2 - t1)
        totals.append(t2 - t0)
    print(ds)
    results = [
        (f"load ({how})", min(loads), statistics.median(loads)),
        ("rows 90, first call (pairs PMU/truth)", min(firsts), statistics.median(firsts)),
        ("load + rows 90 (the target)", min(totals), statistics.median(totals)),
    ]
    best, med, rows = timed(lambda: ds.rows(lags=(0, 1, 2)), args.repeats)
    results.append(("rows 90 again (sin, cos, omega)", best, med))
    best, med, _ = timed(
        lambda: ds.rows(lags=(0, 2), targets=("sin_delta", "cos_delta", "omega_pu@t+1")),
        args.repeats,
    )
    results.append(("rows 60 + omega@t+1", best, med))
    best, med, _ = timed(lambda: ds.rows(lags=(0, 1, 2), dtype=np.float32), args.repeats)
    results.append(("rows 90 float32", best, med))

    pmu = ds.table("pmu").values
    best, med, _ = timed(pmu.copy, args.repeats)
    results.append((f"baseline: copy pmu {pmu.shape}", best, med))
    shape = rows.x.shape
    best, med, _ = timed(lambda: np.full(shape, 1.0), args.repeats)
    results.append((f"baseline: alloc+fill x {shape}", best, med))

    print(f"{'what':<60} {'best s':>8} {'median s':>9}")
    for name, b, m in results:
        print(f"{name:<60} {b:8.3f} {m:9.3f}")
    print(f"x {rows.x.shape}, y {rows.y.shape}; target: load + 90-input table < 2 s")


if __name__ == "__main__":
    main()
