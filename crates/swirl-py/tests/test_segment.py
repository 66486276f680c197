"""Phase I through Python gives the same bytes as `swirl segment`."""
from __future__ import annotations

import json

import numpy as np
import pytest

import swirl
from conftest import FIXTURES, read_demo_dir, run_cli

SYNTHETIC = sorted(p for p in (FIXTURES / "synthetic").iterdir() if p.is_dir())


@pytest.mark.parametrize("fixture", SYNTHETIC, ids=lambda p: p.name)
def test_segment_matches_cli_on_synthetic_fixtures(fixture, swirl_bin, tmp_path):
    out = tmp_path / "seg.json"
    run_cli(swirl_bin, "segment", str(fixture), "--out", str(out))
    states, _, cols, sources = read_demo_dir(fixture)
    seg = swirl.segment(states, columns=cols, sources=sources)
    assert seg.to_json() == out.read_text()
    assert len(seg) == len(json.loads(out.read_text())["regions"]) > 0


@pytest.mark.parametrize(
    "flags,kwargs",
    [
        (["--window", "3", "--seed", "7"], dict(window=3, seed=7)),
        (["--plain"], dict(plain=True)),
        (["--kernel", "rbf", "--gamma", "0.5", "--prune", "0.6"], dict(kernel="rbf", gamma=0.5, prune=0.6)),
        (["--no-merge", "--region-probability", "0.9"], dict(merge=False, region_probability=0.9)),
    ],
    ids=["window-seed", "plain", "rbf", "no-merge"],
)
def test_segment_parameters_match_cli_flags(flags, kwargs, swirl_bin, tmp_path):
    fixture = SYNTHETIC[0]
    out = tmp_path / "seg.json"
    run_cli(swirl_bin, "segment", str(fixture), "--out", str(out), *flags)
    states, _, cols, sources = read_demo_dir(fixture)
    seg = swirl.segment(states, columns=cols, sources=sources, **kwargs)
    assert seg.to_json() == out.read_text()


def test_segmentation_accessors_and_round_trip(tmp_path):
    states, _, cols, _ = read_demo_dir(SYNTHETIC[-1])
    seg = swirl.segment(states)
    p = states[0].shape[1]
    assert seg.columns == [f"x{j}" for j in range(p)]
    assert seg.sources == [f"demos[{i}]" for i in range(len(states))]
    assert seg.lengths == [len(s) for s in states]
    assert len(seg.transitions) == len(states)
    for row in seg.transitions:
        assert len(row) == len(seg)
        assert row == sorted(row)
    for r in seg.regions:
        assert r.mean.shape == (p,) and r.covariance.shape == (p, p)
        assert np.allclose(r.covariance, r.covariance.T)
        assert np.all(np.linalg.eigvalsh(r.covariance) > 0)
        lo, hi = r.time
        assert lo <= hi
        assert r.contains(r.mean)
    back = swirl.Segmentation.from_json(seg.to_json())
    assert back == seg and back.to_json() == seg.to_json()
    p = tmp_path / "s.json"
    seg.save(str(p))
    assert p.read_text() == seg.to_json()
    assert swirl.Segmentation.load(str(p)) == seg


def test_same_seed_same_bytes_and_input_not_modified():
    states, _, _, _ = read_demo_dir(SYNTHETIC[0])
    copies = [s.copy() for s in states]
    a = swirl.segment(states, seed=11).to_json()
    b = swirl.segment(states, seed=11).to_json()
    assert a == b
    for s, c in zip(states, copies):
        assert np.array_equal(s, c)


def test_float32_and_fortran_order_inputs_are_accepted():
    states, _, _, _ = read_demo_dir(SYNTHETIC[0])
    ref = swirl.segment(states).to_json()
    assert swirl.segment([np.asfortranarray(s) for s in states]).to_json() == ref
    assert swirl.segment([s.tolist() for s in states]).to_json() == ref
    assert len(swirl.segment([s.astype(np.float32) for s in states])) > 0


def test_segment_params_reports_the_effective_parameters():
    p = swirl.segment_params(window=4)
    assert p["window"] == 4 and p["seed"] == swirl.segment_params()["seed"]
    assert swirl.segment_params(kernel="rbf", gamma=0.25)["kernel"] == {"rbf": {"gamma": 0.25}}
    assert swirl.segment_params(plain=True) != swirl.segment_params()


FORMATS = FIXTURES / "formats"


@pytest.mark.parametrize("name", ["lin-5x3.npz", "lin-5x3.parquet"])
def test_npz_and_parquet_segment_as_the_csv_files(name, swirl_bin, tmp_path):
    """The same data as numpy arrays and as LeRobot Parquet episodes give the
    segmentation `swirl segment` gives on the CSV files (all but the
    sources, which name the files)."""
    out = tmp_path / "seg.json"
    run_cli(swirl_bin, "segment", str(FIXTURES / "synthetic" / "lin-5x3"), "--out", str(out))
    cli = json.loads(out.read_text())
    states, _, cols, sources = swirl.read_demos(FORMATS / name)
    assert len(states) == len(cli["sources"])
    got = json.loads(swirl.segment(states, columns=cols).to_json())
    for key in ("regions", "transitions", "lengths", "columns"):
        assert got[key] == cli[key], key


def test_parquet_written_by_pyarrow_segments_as_the_csv_files(swirl_bin, tmp_path):
    """A LeRobot-layout file written here by pyarrow, not only the committed one."""
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    states, _, cols, _ = swirl.read_demos(FIXTURES / "synthetic" / "lin-5x3")
    ep, fr, st = [], [], []
    for i, s in enumerate(states):
        for t, row in enumerate(s):
            ep.append(i)
            fr.append(t)
            st.append([float(v) for v in row])
    path = tmp_path / "demos.parquet"
    pq.write_table(
        pa.table({"episode_index": ep, "frame_index": fr, "observation.state": st}), path
    )
    back, _, _, sources = swirl.read_demos(path)
    assert sources[0].endswith("[episode 0]")
    a = json.loads(swirl.segment(states, columns=cols).to_json())
    b = json.loads(swirl.segment(back, columns=cols).to_json())
    assert a["regions"] == b["regions"] and a["transitions"] == b["transitions"]


def test_parquet_without_its_column_is_one_line_value_error(tmp_path):
    with pytest.raises(ValueError) as e:
        swirl.read_demos(FORMATS / "lin-5x3.parquet", column="observation.missing")
    msg = str(e.value)
    assert "\n" not in msg and "observation.missing" in msg and "lin-5x3.parquet" in msg


@pytest.mark.parametrize("compression", ["zstd", "gzip", "lz4", "snappy", "none"])
def test_compressed_parquet_reads_as_the_uncompressed(compression, tmp_path):
    """Datasets come compressed with ZSTD or GZIP (and LZ4, Snappy): pyarrow
    writes each, and every one reads back as the same states."""
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    rng = np.random.default_rng(0)
    states = [rng.normal(size=(40 + 7 * i, 3)) for i in range(3)]
    ep = [i for i, s in enumerate(states) for _ in range(len(s))]
    fr = [t for s in states for t in range(len(s))]
    st = [[float(v) for v in row] for s in states for row in s]
    path = tmp_path / f"demos-{compression}.parquet"
    pq.write_table(
        pa.table({"episode_index": ep, "frame_index": fr, "observation.state": st}),
        path,
        compression=compression,
    )
    codec = pq.ParquetFile(path).metadata.row_group(0).column(0).compression
    # The file really is compressed as asked (pyarrow's "lz4" is LZ4 or LZ4_RAW by version).
    want = {"none": {"UNCOMPRESSED"}, "lz4": {"LZ4", "LZ4_RAW"}}.get(compression, {compression.upper()})
    assert codec in want
    back, _, _, _ = swirl.read_demos(path)
    assert len(back) == 3 and all(np.array_equal(a, b) for a, b in zip(states, back))
