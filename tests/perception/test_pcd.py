"""The PCD reader and writer, and the LZF decoder of binary_compressed files."""

from __future__ import annotations

import numpy as np
import pytest

from sati.perception.lzf import LzfError, lzf_compress_literal, lzf_decompress
from sati.perception.pcd import PcdError, read_pcd, write_pcd
from testsupport import shared_data_file


def test_lzf_decodes_literals_back_references_and_overlapping_runs() -> None:
    # "abc" literal, then a back reference of length 7 at distance 3 (overlapping: repeats
    # "abc"), then a long reference (length code 7 + extra byte) at distance 1.
    stream = bytes([2]) + b"abc" + bytes([(5 << 5) | 0, 2]) + bytes([(7 << 5) | 0, 3, 0])
    assert lzf_decompress(stream, 3 + 7 + 12) == b"abc" + b"abcabca" + b"a" * 12


def test_lzf_literal_stream_round_trips() -> None:
    data = bytes(range(256)) * 5 + b"tail"
    assert lzf_decompress(lzf_compress_literal(data), len(data)) == data


@pytest.mark.parametrize("stream, size, message", [
    (bytes([5]) + b"ab", 6, "overflows"),               # literal run past the input's end
    (bytes([2]) + b"abc" + bytes([(1 << 5) | 0, 9]), 6, "outside"),  # reference before the start
    (bytes([2]) + b"abc", 10, "decoded to 3 bytes"),     # shorter than announced
])
def test_lzf_refuses_corrupt_streams(stream: bytes, size: int, message: str) -> None:
    with pytest.raises(LzfError, match=message):
        lzf_decompress(stream, size)


@pytest.mark.parametrize("data", ["ascii", "binary", "binary_compressed"])
def test_write_then_read_round_trips_every_format(tmp_path, data: str) -> None:
    rng = np.random.default_rng(4)
    xyz = rng.normal(size=(6, 8, 3)).astype(np.float32)
    xyz[2, 3] = np.nan
    rgb = rng.integers(0, 256, size=(6, 8, 3), dtype=np.uint8)
    path = tmp_path / f"cloud_{data}.pcd"
    write_pcd(path, xyz, rgb, data=data)
    dut = read_pcd(path)
    assert (dut.width, dut.height) == (8, 6)
    np.testing.assert_array_equal(np.isnan(dut.xyz), np.isnan(xyz))
    np.testing.assert_array_equal(dut.xyz[~np.isnan(xyz)], xyz[~np.isnan(xyz)])  # exact: float32 round trip
    np.testing.assert_array_equal(dut.rgb, rgb)


def test_reads_padding_multi_count_fields_and_uint_rgba(tmp_path) -> None:
    """A binary file as PCL writes PointXYZRGBA plus a padding field and a 2-count field."""
    n = 4
    dtype = np.dtype([("x", "<f4"), ("y", "<f4"), ("z", "<f4"), ("_", "u1", (4,)), ("rgba", "<u4"), ("h", "<f4", (2,))])
    rec = np.zeros(n, dtype)
    rec["x"], rec["y"], rec["z"] = np.arange(n), 1.0, 2.0
    rec["rgba"] = (0xFF << 24) | (10 << 16) | (20 << 8) | 30
    header = ("VERSION 0.7\nFIELDS x y z _ rgba h\nSIZE 4 4 4 1 4 4\nTYPE F F F U U F\nCOUNT 1 1 1 4 1 2\n"
              f"WIDTH 2\nHEIGHT 2\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA binary\n").encode()
    path = tmp_path / "padded.pcd"
    path.write_bytes(header + rec.tobytes())
    dut = read_pcd(path)
    assert dut.xyz.shape == (2, 2, 3)
    assert dut.xyz[1, 1, 0] == 3.0
    assert dut.rgb[0, 0].tolist() == [10, 20, 30]


@pytest.mark.parametrize("header, message", [
    ("VERSION 0.7\nFIELDS x y\nSIZE 4 4\nTYPE F F\nCOUNT 1 1\nWIDTH 1\nPOINTS 1\nDATA ascii\n", "no 'z' field"),
    ("VERSION 0.7\nFIELDS x y z\nWIDTH 2\nHEIGHT 2\nPOINTS 3\nDATA ascii\n", "differs from WIDTH"),
    ("VERSION 0.7\nFIELDS x y z\nWIDTH 1\nPOINTS 1\nDATA lzma\n", "unknown DATA"),
    ("VERSION 0.7\nFIELDS x y z\nWIDTH 1\n", "no DATA line"),
])
def test_malformed_headers_are_refused_with_a_reason(tmp_path, header: str, message: str) -> None:
    path = tmp_path / "bad.pcd"
    path.write_bytes(header.encode())
    with pytest.raises(PcdError, match=message):
        read_pcd(path)


def test_truncated_binary_data_is_refused(tmp_path) -> None:
    path = tmp_path / "short.pcd"
    write_pcd(path, np.zeros((4, 4, 3), np.float32), data="binary")
    path.write_bytes(path.read_bytes()[:-10])
    with pytest.raises(PcdError, match="expected"):
        read_pcd(path)


def test_reads_pcl_binary_compressed_test_data() -> None:
    dut = read_pcd(shared_data_file("table_scene_mug_stereo_textured.pcd"))
    assert (dut.width, dut.height) == (640, 480)
    # PCL's own loader counts 209280 finite points in this file (cpp/tests/perception).
    assert int(np.isfinite(dut.xyz[..., 2]).sum()) == 209280
    finite = dut.xyz[np.isfinite(dut.xyz[..., 2])]
    assert 0.5 < float(np.median(finite[:, 2])) < 1.5  # a tabletop about a metre away
    assert dut.rgb is not None and dut.rgb.reshape(-1, 3).std(axis=0).min() > 5  # real texture
