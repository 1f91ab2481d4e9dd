"""The compiled bindings (`rotorest._rotorest`) against independent readers and closed forms.

The dataset loader is checked against the official `mcap` package decoding the same file as
docs/dataset.md §4 describes; the sweep that writes it is a tiny grid on the EMT engine (one
condition of `mis-reduced`, three fault durations, 0.4 s runs) made through the binding itself.
"""

import json
import struct

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.writer import Writer

import rotorest
from rotorest import _rotorest

TINY_GRID = {
    "case": "mis-reduced",
    "levels": ["100"],
    "topologies": ["base"],
    "places": ["1"],
    "fault_types": ["3ph"],
    "clearing_schemes": ["self"],
    "clearing_times": {"mode": "explicit", "times_s": [0.05, 0.1, 0.2]},
    "cct_search": {"enabled": False},
    "t_end_s": 0.4,
}


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep") / "tiny.mcap"
    summary = _rotorest.sweep(TINY_GRID, out, jobs=2)
    return out, summary


def official_compact_view(path):
    """Metadata and `/scenario` payloads decoded with nothing but `mcap`, `json` and numpy."""
    with open(path, "rb") as f:
        reader = make_reader(f)
        meta = {m.name: m.metadata for m in reader.iter_metadata()}["rotorest.sweep"]
    records = []
    with open(path, "rb") as f:
        for _, _, msg in make_reader(f).iter_messages(topics=["/scenario"], log_time_order=False):
            p = msg.data
            (h,) = struct.unpack_from("<I", p, 8)
            header = json.loads(p[12 : 12 + h])
            off = (12 + h + 7) // 8 * 8
            tables = {}
            for t in header["tables"]:
                n = len(t["columns"]) * t["rows"]
                a = np.frombuffer(p, "<f8", count=n, offset=off).reshape(len(t["columns"]), -1)
                tables[t["name"]] = (t["columns"], a)
                off += 8 * n
            records.append((header["params"], tables))
    return meta, records


def test_sweep_summary_counts_the_tiny_grid(tiny_sweep):
    path, summary = tiny_sweep
    assert summary == {
        "output": str(path),
        "conditions": 1,
        "scenarios": 3,
        "failed": 0,
        "cct_not_found": 1,
        "resumed": 0,
        "torn_bytes_dropped": 0,
    }


def test_load_dataset_matches_the_official_mcap_reader_bit_for_bit(tiny_sweep):
    # Reference: the `mcap` package (1.6.0) and the payload layout of docs/dataset.md §3.2,
    # decoded independently of the Rust reader; values must agree exactly (same f64 bits).
    path, _ = tiny_sweep
    meta, records = official_compact_view(path)
    got = _rotorest.load_dataset(path)

    assert set(got) == {"schema_version", "info", "params", "tables"}
    assert got["schema_version"] == int(meta["schema_version"]) == 1
    assert got["info"]["software"] == meta["software"]
    assert got["info"]["shard"] == meta["shard"] == "1/1"
    assert json.loads(got["info"]["grid"]) == json.loads(meta["grid"])
    assert json.loads(got["info"]["conditions"]) == json.loads(meta["conditions"])
    assert got["params"] == [p for p, _ in records]
    assert [p["index"] for p in got["params"]] == [0, 1, 2]

    assert set(got["tables"]) == set(records[0][1]) == {"pmu", "truth"}
    for name, table in got["tables"].items():
        values, offsets = table["values"], table["offsets"]
        assert values.dtype == np.float64 and values.flags.c_contiguous
        assert offsets.dtype == np.int64 and offsets.shape == (len(records) + 1,)
        assert table["columns"] == records[0][1][name][0]
        assert values.shape == (offsets[-1], len(table["columns"]))
        for i, (_, tables) in enumerate(records):
            np.testing.assert_array_equal(values[offsets[i] : offsets[i + 1]], tables[name][1].T)


def test_pmu_table_has_one_report_per_cycle_and_the_30_quantities(tiny_sweep):
    # Thesis Table 5.12: 30 PMU quantities, plus time and frequency; one report per cycle at
    # 60 Hz over 0.4 s gives 25 reports (0 … 0.4 s inclusive).
    path, _ = tiny_sweep
    pmu = _rotorest.load_dataset(path)["tables"]["pmu"]
    assert pmu["columns"] == ["time_s", *rotorest.COLUMNS, "frequency_hz"]
    assert list(np.diff(pmu["offsets"])) == [25, 25, 25]
    np.testing.assert_allclose(pmu["values"][:25, 0], np.arange(25) / 60.0, rtol=0, atol=1e-12)


def test_load_dataset_missing_file_raises_file_not_found_naming_it(tmp_path):
    missing = tmp_path / "nope.mcap"
    with pytest.raises(FileNotFoundError, match=r"nope\.mcap"):
        _rotorest.load_dataset(missing)


def test_load_dataset_garbage_raises_dataset_error(tmp_path):
    bad = tmp_path / "garbage.mcap"
    bad.write_bytes(b"this is not an mcap file at all" * 10)
    with pytest.raises(_rotorest.DatasetError, match=r"garbage\.mcap") as e:
        _rotorest.load_dataset(bad)
    assert isinstance(e.value, ValueError)


def test_load_dataset_truncated_file_raises_dataset_error(tiny_sweep, tmp_path):
    path, _ = tiny_sweep
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size // 3])
    with pytest.raises(_rotorest.DatasetError, match=r"cut\.mcap"):
        _rotorest.load_dataset(cut)


def rewrite(path, out, *, metadata=None, payloads=None):
    """A copy of a dataset's compact view made with the `mcap` package, optionally altered."""
    meta, _ = official_compact_view(path)
    with open(path, "rb") as f:
        original = [m.data for _, _, m in make_reader(f).iter_messages(topics=["/scenario"])]
    payloads = original if payloads is None else payloads(original)
    with open(out, "wb") as f:
        w = Writer(f)
        w.start(profile="rotorest", library="test")
        if metadata is not False:
            w.add_metadata("rotorest.sweep", {**meta, **(metadata or {})})
        channel = w.register_channel("/scenario", "rotorest-scenario-v1", 0)
        for i, p in enumerate(payloads):
            w.add_message(channel, log_time=i, data=p, publish_time=i)
        w.finish()
    return out


def test_load_dataset_reads_a_copy_written_by_the_official_writer(tiny_sweep, tmp_path):
    # Independent writer: the same payloads re-chunked by the `mcap` package read back the same.
    path, _ = tiny_sweep
    copy = rewrite(path, tmp_path / "copy.mcap")
    a, b = _rotorest.load_dataset(path), _rotorest.load_dataset(copy)
    assert a["params"] == b["params"]
    for name in a["tables"]:
        np.testing.assert_array_equal(a["tables"][name]["values"], b["tables"][name]["values"])


def test_load_dataset_refuses_an_mcap_without_sweep_metadata(tiny_sweep, tmp_path):
    path, _ = tiny_sweep
    other = rewrite(path, tmp_path / "other.mcap", metadata=False)
    with pytest.raises(_rotorest.DatasetError, match="not a rotorest dataset"):
        _rotorest.load_dataset(other)


def test_load_dataset_refuses_an_unknown_schema_version(tiny_sweep, tmp_path):
    path, _ = tiny_sweep
    v2 = rewrite(path, tmp_path / "v2.mcap", metadata={"schema_version": "2"})
    with pytest.raises(_rotorest.DatasetError, match="file has version 2"):
        _rotorest.load_dataset(v2)


def test_load_dataset_refuses_scenarios_whose_columns_differ(tiny_sweep, tmp_path):
    path, _ = tiny_sweep

    def rename_first_pmu_column_of_scenario_2(payloads):
        p = payloads[2]
        (h,) = struct.unpack_from("<I", p, 8)
        # Same length, so the data offset is unchanged.
        header = p[12 : 12 + h].replace(b'"time_s"', b'"time_x"', 1)
        return [*payloads[:2], p[:12] + header + p[12 + h :]]

    odd = rewrite(path, tmp_path / "odd.mcap", payloads=rename_first_pmu_column_of_scenario_2)
    with pytest.raises(_rotorest.DatasetError, match=r"scenario 2 .*table '(pmu|truth)'"):
        _rotorest.load_dataset(odd)


def test_load_dataset_refuses_a_payload_shorter_than_its_header_says(tiny_sweep, tmp_path):
    path, _ = tiny_sweep
    short = rewrite(path, tmp_path / "short.mcap", payloads=lambda ps: [ps[0][:-8], *ps[1:]])
    with pytest.raises(_rotorest.DatasetError, match="scenario 0"):
        _rotorest.load_dataset(short)
