import pytest

import contactnet as cn
from contactnet.io import FORMATS


def test_read_dispatches_parquet_by_sniffing_and_by_name():
    p = cn.datasets.path("lattice-2d")
    a = cn.read(p)
    b = cn.read(p, format="parquet")
    assert a.path == b.path == p
    assert [s.frame for s in cn.iter_read(p)] == [0, 1, 2]
    assert [s.frame for s in cn.iter_read(p, frames=[2])] == [2]


def test_unknown_format_error_lists_known_formats_and_shows_format_kwarg(tmp_path):
    f = tmp_path / "mystery.bin"
    f.write_bytes(b"\x00\x01\x02")
    with pytest.raises(cn.FormatError) as e:
        cn.read(f)
    msg = str(e.value)
    for name in FORMATS:
        assert name in msg
    assert "format=" in msg
    with pytest.raises(cn.FormatError, match="Unknown format 'xyz'"):
        cn.read(f, format="xyz")
