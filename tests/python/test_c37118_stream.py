"""`rotorgen estimate` against a real C37.118.2 peer (issue 17): the `synchrophasor` package
(pyPMU, an independent Python implementation of IEEE C37.118.2) is the PMU. It streams one
scenario of a tiny sweep; the estimates that come out must be bit for bit those of `mlp-infer`
run offline (through the binding) on the same reports, as the stream carries them (float32
phasors in volts and amperes, divided by the mapping file's per-unit bases).

pyPMU 1.0.0a0 (2017) uses ``collections.Sequence``, gone since Python 3.10: without the alias
below its PMU answers every command with "Received unknown message". It also reads one frame
per ``recv``, so the client sends its commands apart. It does not set SO_REUSEADDR on the
client side, so each test binds a fresh port. Its own PDC reads coalesced frames as one, so it
is used as the PMU only.
"""

from __future__ import annotations

import collections
import collections.abc
import json
import socket
import subprocess
import time

import numpy as np
import pytest

collections.Sequence = collections.abc.Sequence  # type: ignore[attr-defined]
pytest.importorskip("synchrophasor")
torch = pytest.importorskip("torch")
pytest.importorskip("safetensors")

from rust_programs import rust_command  # noqa: E402
from synchrophasor.frame import ConfigFrame2, DataFrame  # noqa: E402
from synchrophasor.pmu import Pmu  # noqa: E402

from rotorest._rotorest import Estimator  # noqa: E402
from rotorest.dataset import Dataset  # noqa: E402
from rotorest.export import to_bytes  # noqa: E402
from rotorest.mlp import RotorMLP, input_names  # noqa: E402

IDCODE = 7734
SOC0 = 1_800_000_000
RATE = 60  # kundur-omib is a 60 Hz system; one report per cycle
V_BASE = 230e3 / 3.0**0.5  # rated phase-to-ground RMS voltage, V (any positive base works)
I_BASE = 1000.0  # A


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def model_bytes(columns: list[str], reports: np.ndarray) -> bytes:
    """Three untrained 2·N-10-10 nets on the dataset's layout (inputs at t and t-2), scaled to its
    ranges: the estimator's arithmetic is what is compared, not its accuracy."""
    torch.manual_seed(17)
    lo = torch.tensor(np.tile(reports.min(axis=0) - 0.1, 2))
    hi = torch.tensor(np.tile(reports.max(axis=0) + 0.1, 2))
    nets = {}
    for name, out, y_range in [
        ("sin_delta", "sin_delta", (-1.0, 1.0)),
        ("cos_delta", "cos_delta", (-1.0, 1.0)),
        ("omega", "omega_pu", (0.95, 1.05)),
    ]:
        net = RotorMLP(input_names((0, 2), columns), [out], hidden=(10, 10), report=columns)
        net.set_scaling(lo, hi, torch.tensor([y_range[0]]), torch.tensor([y_range[1]]))
        nets[name] = net
    return to_bytes(nets)


def stems(columns: list[str]) -> list[str]:
    return [c.removesuffix("_mag_pu") for c in columns if c.endswith("_mag_pu")]


def base(stem: str) -> float:
    return V_BASE if stem.startswith("v") else I_BASE


def config(stems_: list[str]) -> ConfigFrame2:
    # Polar float phasors, float analogs, integer FREQ/DFREQ (FORMAT 0x0007): pyPMU range-checks
    # a float FREQ as a deviation (±32.767), where the standard sends the frequency itself.
    units = [(0, "v") if s.startswith("v") else (0, "i") for s in stems_]
    return ConfigFrame2(
        IDCODE, 1_000_000, 1, "ROTOREST TEST", IDCODE, (True, True, True, False),
        len(stems_), 0, 0, stems_, units, [], [], 60, 1, RATE,
    )  # fmt: skip


def frames(cfg: ConfigFrame2, stems_: list[str], reports: np.ndarray, columns: list[str]):
    """The scenario's reports as pyPMU data frames, time-stamped one cycle apart."""
    ok = ("ok", True, "timestamp", False, False, False, 0, "<10", 0)
    for k, row in enumerate(reports):
        phasors = []
        for s in stems_:
            mag = row[columns.index(f"{s}_mag_pu")] * base(s)
            ang = row[columns.index(f"{s}_ang_rad")]
            phasors.append((float(mag), float(ang)))
        fraction = round((k % RATE) * 1_000_000 / RATE)
        # A tuple, not 0: pyPMU reads a FRACSEC of 0 as "now".
        frasec = (fraction, "+", False, False, 0)
        yield DataFrame(IDCODE, ok, phasors, 0, 0, [], [], cfg, SOC0 + k // RATE, frasec)


def as_streamed(reports: np.ndarray, columns: list[str]) -> np.ndarray:
    """The reports as the client rebuilds them: float32 on the wire, magnitudes over the base
    in float64 (the binding's push then rounds to float32, as the client does)."""
    out = np.empty_like(reports)
    for j, c in enumerate(columns):
        wire = reports[:, j].astype(np.float32).astype(np.float64)
        if c.endswith("_mag_pu"):
            s = c.removesuffix("_mag_pu")
            wire = (reports[:, j] * base(s)).astype(np.float32).astype(np.float64) / base(s)
        out[:, j] = wire
    return out


def test_pypmu_stream_gives_the_offline_estimates_bit_for_bit(kundur_sweep, tmp_path):
    ds = Dataset(kundur_sweep("c37118"))
    columns = ds.phasor_columns
    table = ds.table("pmu")
    idx = [table.columns.index(c) for c in columns]
    reports = table.scenario(0)[:, idx]
    n = len(reports)
    assert n > 10
    model = tmp_path / "model.safetensors"
    model.write_bytes(model_bytes(columns, reports))
    mapping = tmp_path / "map.toml"
    mapping.write_text(f"nominal_voltage_v = {V_BASE!r}\nnominal_current_a = {I_BASE!r}\n")

    names = stems(columns)
    cfg = config(names)
    port = free_port()
    pmu = Pmu(pmu_id=IDCODE, data_rate=RATE, port=port, ip="127.0.0.1", set_timestamp=False)
    pmu.logger.setLevel("WARNING")
    pmu.set_configuration(cfg)
    pmu.set_header("rotorest test PMU")
    pmu.run()
    command = [
        *rust_command("rotorgen"), "estimate", "--model", str(model), "--map", str(mapping),
        "--connect", f"127.0.0.1:{port}", "--idcode", str(IDCODE),
        "--max-frames", str(n), "--stall-timeout", "20", "--give-up-after", "3",
    ]  # fmt: skip
    proc = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not pmu.client_buffers and time.monotonic() < deadline and proc.poll() is None:
            time.sleep(0.05)
        if not pmu.client_buffers:
            proc.kill()
            pytest.fail(f"rotorgen never connected: {proc.communicate()[1]}")
        for frame in frames(cfg, names, reports, columns):
            pmu.send(frame)
        out, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0, err
    summary = next(
        json.loads(line.removeprefix("rotorgen estimate: "))["summary"]
        for line in err.splitlines()
        if line.startswith('rotorgen estimate: {"summary"')
    )
    assert summary["data_frames"] == n, summary
    for fault in ("gaps", "late_frames", "crc_errors", "resyncs", "stat_invalid", "cfg_changes"):
        assert summary[fault] == 0, summary
    lines = [json.loads(line) for line in out.splitlines()]
    assert len(lines) == n - 2 and all(line["valid"] for line in lines)
    assert not any(line["after_gap"] for line in lines)
    offline = Estimator(model.read_bytes()).run(as_streamed(reports, columns))
    for key in ("delta_rad", "omega_pu"):
        live = np.array([line[key] for line in lines])
        np.testing.assert_array_equal(live, offline[key][2:], err_msg=key)
    # Times from SOC/FRACSEC: one report per cycle.
    t = np.array([line["time_s"] for line in lines]) - SOC0
    np.testing.assert_allclose(np.diff(t), 1 / RATE, atol=2e-6)
