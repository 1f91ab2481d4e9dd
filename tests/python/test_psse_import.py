"""The PSS/E import on the files ANDES 2.0.0 ships (read from the installed package, never
copied into this repository), checked against ANDES itself.

1. ``rotorgen case import`` of ``kundur/kundur.raw`` + ``kundur_full.dyr`` reproduces the
   checked-in built-in ``kundur-two-area`` byte for byte (so the built-in is the importer's
   output, not an edited file).
2. Our load flow on that case (``rotorest.load_flow``, emt-core's Newton-Raphson) against
   ANDES's power flow on the same RAW, run here: |V| within 1e-4 pu and angles within 0.01 deg
   at every bus. ANDES is an independent implementation (a peer), so this checks the import's
   per-unit bases and the mapping of every network element, not only the solver.

ANDES is in requirements/test.txt (see andes_peer.py for how a missing ANDES is handled).
"""

import math
import pathlib
import subprocess

from andes_peer import andes_or_skip, kundur_files
from rust_programs import rust_command

import rotorest

BUILTIN = (
    pathlib.Path(__file__).parents[2] / "crates" / "cases" / "builtin" / "kundur-two-area.toml"
)
# The exact command the built-in was made with; `Toggle` is an ANDES event record (a line trip
# at 2 s), not a PSS/E model.
IMPORT_ARGS = ["--drop", "Toggle", "--name", "kundur-two-area"]


def test_builtin_kundur_is_the_import_of_the_andes_files(tmp_path):
    andes = andes_or_skip()
    raw, dyr = kundur_files(andes)
    out = tmp_path / "kundur-two-area.toml"
    subprocess.run(
        [
            *rust_command("rotorgen"),
            "case",
            "import",
            str(raw),
            str(dyr),
            "--out",
            str(out),
            *IMPORT_ARGS,
        ],
        check=True,
    )
    assert out.read_text() == BUILTIN.read_text(), (
        "crates/cases/builtin/kundur-two-area.toml differs from the import; regenerate it with "
        f"rotorgen case import {raw} {dyr} --out {BUILTIN} {' '.join(IMPORT_ARGS)}"
    )


def test_load_flow_matches_andes_power_flow():
    andes = andes_or_skip()
    raw, _ = kundur_files(andes)
    ss = andes.load(str(raw), setup=True, no_output=True, default_config=True)
    ss.PFlow.run()
    assert ss.PFlow.converged, "ANDES's power flow did not converge: nothing to compare with"
    theirs = {
        int(idx): (float(v), float(a))
        for idx, v, a in zip(ss.Bus.idx.v, ss.Bus.v.v, ss.Bus.a.v, strict=True)
    }
    ours = rotorest.load_flow("kundur-two-area")
    assert sorted(int(b) for b in ours["bus"]) == sorted(theirs)
    dv = max(abs(v - theirs[int(b)][0]) for b, v in zip(ours["bus"], ours["v_pu"], strict=True))
    da = max(
        abs(a - math.degrees(theirs[int(b)][1]))
        for b, a in zip(ours["bus"], ours["angle_deg"], strict=True)
    )
    print(f"kundur-two-area vs ANDES: max |dV| = {dv:.2e} pu, max |dangle| = {da:.2e} deg")
    assert dv <= 1e-4
    assert da <= 0.01
