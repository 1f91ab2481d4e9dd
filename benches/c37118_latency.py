"""Latency of `rotorgen estimate` on loopback: a C37.118.2 data frame sent → its estimate read.

    python benches/c37118_latency.py [--rotorgen PATH] [--frames 2000]

A PMU of this script's own (a TCP server, frames built with ``struct`` and the standard
library's CRC-CCITT, ``binascii.crc_hqx``) serves the thesis model's 30 channels
(`crates/mlp-infer/tests/fixtures/torch_thesis_60_10_10.safetensors`). After the warm-up it
sends one data frame at a time and waits for its JSON line on rotorgen's stdout before the
next, so each figure is one frame's whole trip: loopback TCP, framing, CRC, decoding, the
channel map, the estimator's push, the JSON line and the pipe back to this script. It measures;
it asserts nothing. ``--rotorgen`` defaults to ``$ROTORGEN`` or ``rotorgen`` on the PATH; say
which build (release or the test profile) a figure came from.
"""

from __future__ import annotations

import argparse
import binascii
import json
import math
import os
import pathlib
import socket
import struct
import subprocess
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
MODEL = ROOT / "crates/mlp-infer/tests/fixtures/torch_thesis_60_10_10.safetensors"
IDCODE, SOC0, RATE = 60, 1_800_000_000, 60


def frame(kind: int, body: bytes, soc: int = SOC0, fraction: int = 0) -> bytes:
    raw = struct.pack(">BBHHII", 0xAA, kind << 4 | 2, len(body) + 16, IDCODE, soc, fraction)
    raw += body
    return raw + struct.pack(">H", binascii.crc_hqx(raw, 0xFFFF))


def layout(path: pathlib.Path) -> list[str]:
    data = path.read_bytes()
    (n,) = struct.unpack_from("<Q", data)
    return json.loads(data[8 : 8 + n])["__metadata__"]["report"].split(",")


def cfg2(stems: list[str]) -> bytes:
    body = struct.pack(">IH", 1_000_000, 1) + b"BENCH PMU".ljust(16)
    body += struct.pack(">HHHHH", IDCODE, 0x0007, len(stems), 0, 0)
    body += b"".join(s.encode().ljust(16) for s in stems)
    body += b"".join(struct.pack(">I", 0 if s.startswith("v") else 1 << 24) for s in stems)
    return frame(3, body + struct.pack(">HHh", 0, 1, RATE))


def data(stems: list[str], k: int) -> bytes:
    body = struct.pack(">H", 0)
    for j, _ in enumerate(stems):
        body += struct.pack(">ff", 1.0 + 0.01 * math.sin(k * 0.1 + j), math.sin(0.01 * k + j))
    body += struct.pack(">hh", 0, 0)
    return frame(0, body, SOC0 + k // RATE, round((k % RATE) * 1_000_000 / RATE))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--rotorgen", default=os.environ.get("ROTORGEN", "rotorgen"))
    ap.add_argument("--frames", type=int, default=2000)
    args = ap.parse_args()
    channels = layout(MODEL)
    stems = [c.removesuffix("_mag_pu") for c in channels if c.endswith("_mag_pu")]
    server = socket.create_server(("127.0.0.1", 0))
    port = server.getsockname()[1]
    tmp = pathlib.Path(tempfile.mkdtemp())
    (tmp / "map.toml").write_text("nominal_voltage_v = 1.0\nnominal_current_a = 1.0\n")
    warm, n = 3, args.frames
    proc = subprocess.Popen(
        [args.rotorgen, "estimate", "--model", str(MODEL), "--map", str(tmp / "map.toml"),
         "--connect", f"127.0.0.1:{port}", "--idcode", str(IDCODE), "--max-frames", str(warm + n)],
        stdout=subprocess.PIPE, text=True, bufsize=1,
    )  # fmt: skip
    conn, _ = server.accept()
    conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    buf = b""
    while True:  # commands until turn on (CMD 2); answer send CFG-2 (CMD 5)
        buf += conn.recv(1024)
        while len(buf) >= 18:
            cmd = struct.unpack_from(">H", buf, 14)[0]
            buf = buf[18:]
            if cmd == 5:
                conn.sendall(cfg2(stems))
            if cmd == 2:
                break
        else:
            continue
        break
    assert proc.stdout is not None
    for k in range(warm - 1):
        conn.sendall(data(stems, k))
    latencies = []
    for k in range(warm - 1, warm - 1 + n):
        t0 = time.perf_counter()
        conn.sendall(data(stems, k))
        line = proc.stdout.readline()
        latencies.append(time.perf_counter() - t0)
        assert json.loads(line)["valid"], line
    conn.sendall(data(stems, warm - 1 + n))
    proc.wait(timeout=30)
    latencies.sort()
    q = lambda p: latencies[min(len(latencies) - 1, int(p * len(latencies)))] * 1e6  # noqa: E731
    print(f"{n} frames, frame sent -> estimate read: p50 {q(0.5):.0f} us, p90 {q(0.9):.0f} us, "
          f"p99 {q(0.99):.0f} us, "
          f"max {latencies[-1] * 1e6:.0f} us ({args.rotorgen})")  # fmt: skip


if __name__ == "__main__":
    main()
