"""Time of ``rotorest._rotorest.load_dataset`` beside the official ``mcap`` package on one file.

    python benches/load_dataset.py [PATH] [--repeats 3]

PATH defaults to ``dataset.mcap`` (the default 2880-scenario sweep). Both read the
compact view (docs/dataset.md §4) into numpy: the baseline is the documented ``mcap`` snippet
plus the ``np.concatenate`` into one ``(rows, columns)`` array per table that the loader returns.
Best and median of ``--repeats`` runs each, in one process so the ratio holds on a busy machine.
"""

from __future__ import annotations

import argparse
import json
import struct

import numpy as np
from mcap.reader import make_reader
from timing import timed  # benches/timing.py, beside this script

from rotorest import _rotorest


def with_mcap_package(path: str) -> dict[str, np.ndarray]:
    parts: dict[str, list[np.ndarray]] = {}
    with open(path, "rb") as f:
        for _, _, msg in make_reader(f).iter_messages(topics=["/scenario"], log_time_order=False):
            p = msg.data
            (h,) = struct.unpack_from("<I", p, 8)
            header = json.loads(p[12 : 12 + h])
            off = (12 + h + 7) // 8 * 8
            for t in header["tables"]:
                n = len(t["columns"]) * t["rows"]
                a = np.frombuffer(p, "<f8", count=n, offset=off).reshape(len(t["columns"]), -1)
                parts.setdefault(t["name"], []).append(a.T)
                off += 8 * n
    return {name: np.ascontiguousarray(np.concatenate(a)) for name, a in parts.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("path", nargs="?", default="dataset.mcap")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    best, median, loaded = timed(lambda: _rotorest.load_dataset(args.path), args.repeats)
    pmu = loaded["tables"]["pmu"]["values"]
    print(f"load_dataset     best {best:.3f} s  median {median:.3f} s  pmu {pmu.shape}")
    best_b, median_b, tables = timed(lambda: with_mcap_package(args.path), args.repeats)
    shape = tables["pmu"].shape
    print(f"mcap package     best {best_b:.3f} s  median {median_b:.3f} s  pmu {shape}")
    same = all(np.array_equal(tables[k], loaded["tables"][k]["values"]) for k in tables)
    print(f"ratio (baseline / loader, best) {best_b / best:.1f}x; identical arrays: {same}")


if __name__ == "__main__":
    main()
