"""Rotor-angle trajectories of the imported `kundur-two-area` against ANDES's time-domain run of
the same PSS/E files (peer: ANDES 2.0.0, a phasor-domain simulator, run inside the test).

Two three-phase faults from 0.1 s: at bus 8 (RAW bus '13', between the areas) cleared after
0.1 s by itself, and at bus 7's end of line 7-8 circuit 1 cleared by tripping that line (in
ANDES: a bus-7 fault and the line opened at the clearing instant). Compared: each machine's
angle relative to G1 (the slack machine), so the frames drop out, over the first 2 s.

Tolerances, and why:
- At t = 0 within 0.01 deg: both start from a load flow of the same RAW and the same machine
  data, so only the load flows' convergence (1e-8 pu) separates them.
- Over the run within 20 % of ANDES's excursion of that angle (max - min), ours sampled once
  per PMU report (the truth table's rows). The EMT run differs from the phasor
  one as in the OpenIPSL single-machine test (`crates/emt-core/tests/openipsl_smib.rs`, where
  GENROU agrees within 10 % of the excursion): DC offsets at inception (a braking torque in the
  rotor circuits that phasor models omit), clearing at current zeros (up to half a cycle later
  per phase), and full-order dq0 against GENROU's subtransient model. Here three machine pairs
  swing for 2 s, so a small difference in the inter-area mode's frequency adds up. Measured at
  writing: 11-16 % (bus 8: 0.4, 3.8, 4.4 deg on excursions of 3.8, 29, 33 deg; the line trip:
  0.6, 6.0, 6.5 deg on 4.1, 41, 45 deg).
- Both runs stable.
"""

import numpy as np
import pytest
from andes_peer import andes_or_skip, kundur_fault_run

import rotorest

T_ON_S = 0.1
T_END_S = 2.0


def ours(place: str, clearing: str) -> tuple[np.ndarray, dict[int, np.ndarray], dict]:
    run = rotorest.simulate(
        "kundur-two-area",
        place=place,
        clearing=clearing,
        duration_s=0.1,
        t_end_s=T_END_S,
        pmu=False,
    )
    delta = {b: run.truth[f"delta_g{b}_rad"] for b in (1, 2, 3, 4)}
    return run.time_s, delta, run.summary


@pytest.mark.parametrize(
    ("place", "clearing", "andes_fault"),
    [
        ("bus-8", "self", dict(bus=8)),
        ("L7-8-1-from", "trip", dict(bus=7, trip=(7, 8))),
    ],
)
def test_relative_rotor_angles_match_andes(place, clearing, andes_fault):
    andes = andes_or_skip()
    t_a, d_a = kundur_fault_run(
        andes, t_on_s=T_ON_S, t_clear_s=T_ON_S + 0.1, t_end_s=T_END_S, **andes_fault
    )
    t_o, d_o, summary = ours(place, clearing)
    assert summary["stable"], summary
    for b in (2, 3, 4):
        rel_a = np.degrees(d_a[b] - d_a[1])
        rel_o = np.degrees(d_o[b] - d_o[1])
        assert abs(np.degrees(d_o[b][0] - d_o[1][0]) - rel_a[0]) <= 0.01, (b, rel_a[0])
        excursion = rel_a.max() - rel_a.min()
        gap = np.abs(rel_o - np.interp(t_o, t_a, rel_a)).max()
        print(f"{place} G{b}-G1: max gap {gap:.2f} deg on an excursion of {excursion:.1f} deg")
        assert gap <= 0.2 * excursion, (b, gap, excursion)
        # ANDES stable too: no machine ran away from G1.
        assert np.abs(rel_a).max() < 180.0
