"""ANDES (PyPI, in requirements/test.txt) as an independent peer: its PSS/E files and runs.

Without ANDES the tests that use it skip, except under CI=true, where a missing ANDES is a
broken set-up and fails.
"""

import os
import pathlib

import numpy as np
import pytest


def andes_or_skip():
    try:
        import andes
    except ImportError:
        if os.environ.get("CI", "").lower() in ("true", "1"):
            raise
        pytest.skip("andes is not installed (pip install -r requirements/test.txt)")
    return andes


def kundur_files(andes) -> tuple[pathlib.Path, pathlib.Path]:
    """ANDES 2.0.0's Kundur two-area RAW and DYR, read from the installed package."""
    raw = pathlib.Path(andes.get_case("kundur/kundur.raw"))
    dyr = pathlib.Path(andes.get_case("kundur/kundur_full.dyr"))
    assert raw.is_file() and dyr.is_file(), (raw, dyr)
    return raw, dyr


def kundur_fault_run(
    andes, *, bus: int, t_on_s: float, t_clear_s: float, t_end_s: float, trip=None
) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """ANDES's time-domain run of a bolted bus fault on kundur_full (its `Toggle` events off).

    ``trip`` = (from bus, to bus): the first line between them opens at ``t_clear_s``. Returns
    the time (s) and each GENROU's rotor angle (rad), by its RAW bus number. Fails when ANDES
    does not initialise (its GENROU needs X''q = X''d, which PSS/E's GENROU data always has).
    """
    raw, dyr = kundur_files(andes)
    andes.config_logger(stream_level=50)
    ss = andes.load(str(raw), addfile=str(dyr), setup=False, no_output=True, default_config=True)
    ss.add("Fault", dict(bus=bus, tf=t_on_s, tc=t_clear_s, rf=0.0, xf=1e-4))
    if trip is not None:
        lines = [
            idx
            for idx, b1, b2 in zip(ss.Line.idx.v, ss.Line.bus1.v, ss.Line.bus2.v, strict=True)
            if {int(b1), int(b2)} == set(trip)
        ]
        assert lines, f"no ANDES line between buses {trip}"
        ss.add("Toggle", dict(model="Line", dev=lines[0], t=t_clear_s))
    ss.setup()
    for idx in ss.Toggle.idx.v:
        # kundur_full.dyr's own events (a line trip at 1 s and 2 s), not ours.
        if not (trip is not None and ss.Toggle.t.v[ss.Toggle.idx.v.index(idx)] == t_clear_s):
            ss.Toggle.set_status(idx, 0)
    ss.PFlow.run()
    assert ss.PFlow.converged, "ANDES's power flow did not converge"
    ss.TDS.config.tf = t_end_s
    ss.TDS.config.tstep = 1 / 600
    ss.TDS.config.no_tqdm = 1
    ss.TDS.init()
    assert ss.TDS.initialized, "ANDES's time-domain initialisation failed"
    ss.TDS.run()
    t = np.asarray(ss.dae.ts.t)
    delta = np.asarray(ss.dae.ts.x[:, ss.GENROU.delta.a])
    buses = [int(b) for b in ss.GENROU.bus.v]
    return t, {b: delta[:, k] for k, b in enumerate(buses)}
