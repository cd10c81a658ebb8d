"""Hypothesis fuzz on the bundled real dumps: valid tables or a ContactnetError, nothing else.

The strategies live in ``_mutations.py``; ``benchmarks/fuzz_readers.py`` runs
them with a large budget (``--n 10000``).
"""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import contactnet as cn

from ._mutations import (
    GZIP_OPS,
    LINE_OPS,
    PARTNER,
    SOURCES,
    byte_edit,
    check_snapshots,
    gzip_edit,
    line_edit,
    run,
    truncate,
)

FRACTION = st.floats(0, 1, exclude_max=True)
SETTINGS = settings(
    max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _ok(tmp_path, key, data, gz=False):
    escape = run(tmp_path, key, data, gz)
    assert escape is None, escape


@SETTINGS
@given(
    key=st.sampled_from(sorted(SOURCES)),
    edits=st.lists(st.tuples(FRACTION, st.integers(0, 255)), min_size=1, max_size=8),
)
def test_byte_mutations(tmp_path, key, edits):
    _ok(tmp_path, key, byte_edit(SOURCES[key][0], edits))


@SETTINGS
@given(
    key=st.sampled_from(sorted(SOURCES)),
    op=st.sampled_from(LINE_OPS),
    where=FRACTION,
    other=FRACTION,
)
def test_line_mutations(tmp_path, key, op, where, other):
    _ok(tmp_path, key, line_edit(SOURCES[key][0], op, where, other))


@SETTINGS
@given(key=st.sampled_from(sorted(SOURCES)), where=FRACTION)
def test_truncations(tmp_path, key, where):
    cut = truncate(SOURCES[key][0], where)
    assert run(tmp_path, key, cut, must_fail=not cut.endswith(b"\n")) is None


@SETTINGS
@given(key=st.sampled_from(sorted(SOURCES)), op=st.sampled_from(GZIP_OPS), where=FRACTION)
def test_gzip_damage(tmp_path, key, op, where):
    _ok(tmp_path, key, gzip_edit(SOURCES[key][0], op, where), gz=True)


def test_unmutated_sources_read(tmp_path):
    for key in SOURCES:
        engine = key.split("-")[0]
        cdata, pdata, opts = PARTNER[engine]
        (tmp_path / "c.dat").write_bytes(cdata)
        (tmp_path / "p.dat").write_bytes(pdata)
        snaps = list(cn.iter_read(tmp_path / "c.dat", particles=tmp_path / "p.dat", **opts))
        assert len(snaps) == 1 and snaps[0].n_contacts > 500
        check_snapshots(snaps)
