"""Mutation strategies on the bundled real dumps, shared by the hypothesis fuzz
(``tests/io/test_fuzz.py``, small budget) and ``benchmarks/fuzz_readers.py``
(large budget): plain functions of the drawn parameters, so both draw them
their own way and apply the same edits.
"""

from __future__ import annotations

import gzip
import traceback
from pathlib import Path

import numpy as np

SAMPLES = Path(__file__).resolve().parents[2] / "src" / "contactnet" / "data_samples"
L = SAMPLES / "lammps"
G = SAMPLES / "liggghts"
Y = SAMPLES / "yade"


def head(path, n_frames=1) -> bytes:
    """The first ``n_frames`` frames of a dump."""
    data = path.read_bytes()
    k = 0
    for _ in range(n_frames):
        k = data.find(b"ITEM: TIMESTEP", k + 1)
    return data if k < 0 else data[:k]


SOURCES = {
    "lammps-c": (head(L / "contacts2d.dump"), "contacts"),
    "lammps-p": (head(L / "particles2d.dump"), "particles"),
    "liggghts-c": (head(G / "contacts2d.dump"), "contacts"),
    "liggghts-p": (head(G / "particles2d.dump"), "particles"),
    "yade-c": (sorted(Y.glob("yade2d.*.intrs.csv"))[0].read_bytes(), "contacts"),
    "yade-p": (sorted(Y.glob("yade2d.*.spheres.txt"))[0].read_bytes(), "particles"),
}
PARTNER = {
    "lammps": (
        SOURCES["lammps-c"][0],
        SOURCES["lammps-p"][0],
        {"format": "lammps", "input_script": str(L / "in.compress2d"), "walls": {"types": [2]}},
    ),
    "liggghts": (
        SOURCES["liggghts-c"][0],
        SOURCES["liggghts-p"][0],
        {"format": "liggghts", "input_script": str(G / "in.compress2d")},
    ),
    "yade": (SOURCES["yade-c"][0], SOURCES["yade-p"][0], {"format": "yade"}),
}
LINE_OPS = ["drop", "dup", "swap", "cut", "blank"]
GZIP_OPS = ["gz-truncate", "gz-flip"]


def byte_edit(data: bytes, edits) -> bytes:
    """Set the byte at fraction ``pos`` of the file to ``val``, for each ``(pos, val)``."""
    out = bytearray(data)
    for pos, val in edits:
        out[int(pos * len(out))] = val
    return bytes(out)


def line_edit(data: bytes, op: str, where: float, other: float) -> bytes:
    """Drop, duplicate, swap, halve or blank a line (``where``, ``other``: fractions of the file)."""
    lines = data.split(b"\n")
    a, b = int(where * len(lines)), int(other * len(lines))
    if op == "drop":
        del lines[a]
    elif op == "dup":
        lines.insert(a, lines[a])
    elif op == "swap":
        lines[a], lines[b] = lines[b], lines[a]
    elif op == "cut":
        lines[a] = lines[a][: len(lines[a]) // 2]
    else:
        lines[a] = b""
    return b"\n".join(lines)


def truncate(data: bytes, where: float) -> bytes:
    """The file cut at fraction ``where`` (``head -c``): mid-number, mid-row, mid-header."""
    return data[: max(1, int(where * len(data)))]


def gzip_edit(data: bytes, op: str, where: float) -> bytes:
    """The file gzip-compressed, then cut or with one byte of the deflate stream flipped."""
    z = gzip.compress(data, mtime=0)
    k = 10 + int(
        where * (len(z) - 18)
    )  # inside the deflate stream (10-byte header, 8-byte trailer)
    if op == "gz-truncate":
        return z[:k]
    z = bytearray(z)
    z[k] ^= 0xFF
    return bytes(z)


def check_snapshots(snaps) -> None:
    """What every snapshot a reader returns must satisfy (AssertionError otherwise)."""
    for s in snaps:
        c = s.contacts
        assert np.all(c["i"].to_numpy() < c["j"].to_numpy())
        assert np.all(c["fn"].to_numpy() >= 0) or np.isnan(c["fn"].to_numpy()).all()
        assert s.particles["id"].is_unique
        s.to_arrow()


def run(
    tmp_dir: Path, key: str, mutated: bytes, gz: bool = False, must_fail: bool = False
) -> str | None:
    """Read ``mutated`` in place of the source ``key`` with its partner file.

    Returns None when the reader returned valid snapshots or raised a
    ContactnetError, else the kind of escape: ``"<exception type> at
    <file:line>"`` or ``"invalid snapshot: ..."``.
    """
    import contactnet as cn
    from contactnet.errors import ContactnetError

    engine, which = key.split("-")
    cdata, pdata, opts = PARTNER[engine]
    if which == "c":
        cdata = mutated
    else:
        pdata = mutated
    suffix = ".gz" if gz else ""
    c, p = (
        tmp_dir / f"c.dat{suffix if which == 'c' else ''}",
        tmp_dir / f"p.dat{suffix if which == 'p' else ''}",
    )
    c.write_bytes(cdata)
    p.write_bytes(pdata)
    try:
        try:
            snaps = list(cn.iter_read(c, particles=p, **opts))
        except ContactnetError:
            return None
        except Exception as e:
            tb = traceback.extract_tb(e.__traceback__)[-1]
            return f"{type(e).__name__} at {Path(tb.filename).name}:{tb.lineno}: {str(e)[:100]}"
        try:
            check_snapshots(snaps)
        except AssertionError as e:
            return f"invalid snapshot: {traceback.extract_tb(e.__traceback__)[-1].line}"
        return "truncation accepted: no error for a file cut mid-line" if must_fail else None
    finally:
        c.unlink(missing_ok=True)
        p.unlink(missing_ok=True)
