"""The force-shuffled null model: what is permuted, what is kept, and the seeding."""

import numpy as np
import pandas as pd
import pytest

import contactnet as cn
from contactnet import Box, Dataset, Snapshot
from contactnet.errors import DataError, ParameterError


@pytest.fixture(scope="module")
def frames():
    return cn.datasets.load("lammps-compress-2d")


def _network_fn(s):
    return np.sort(s.contacts["fn"].to_numpy()[s.network_mask()])


def test_multiset_of_forces_and_pairing_kept(frames):
    s = frames[0]
    null = cn.shuffle_forces(s, seed=3)
    assert isinstance(null, Snapshot)
    np.testing.assert_array_equal(_network_fn(null), _network_fn(s))
    # Each contact receives the (fn, ft) of one and the same original contact.
    before = set(zip(s.contacts["fn"], s.contacts["ft"], strict=True))
    after = list(zip(null.contacts["fn"], null.contacts["ft"], strict=True))
    assert all(p in before for p in after)
    pairs = lambda t: sorted(zip(t["fn"], t["ft"], strict=True))  # noqa: E731
    assert pairs(null.contacts) == pairs(s.contacts)
    # ... and the forces did move.
    assert not np.array_equal(null.contacts["fn"].to_numpy(), s.contacts["fn"].to_numpy())


def test_wall_wall_contacts_and_geometry_unchanged(frames):
    s = frames[0]
    null = cn.shuffle_forces(s, seed=0)
    ww = ~s.network_mask()
    assert ww.any()  # the sample has wall-wall contacts
    pd.testing.assert_frame_equal(
        null.contacts.loc[ww, ["i", "j", "fn", "ft"]], s.contacts.loc[ww, ["i", "j", "fn", "ft"]]
    )
    geometry = ["frame", "i", "j", "nx", "ny", "nz", "overlap"]
    pd.testing.assert_frame_equal(null.contacts[geometry], s.contacts[geometry])
    pd.testing.assert_frame_equal(null.particles, s.particles)
    assert null.box == s.box and null.frame == s.frame and null.time == s.time
    # The force vectors are dropped: they cannot follow a moved tangential force.
    assert not {"fx", "fy", "fz"} & set(null.contacts.columns)
    null.validate()


def test_geometry_only_quantity_unchanged(frames):
    s = frames[0]
    null = cn.shuffle_forces(s, seed=5)
    assert cn.LinearityNetwork(null).threshold() == cn.LinearityNetwork(s).threshold()
    np.testing.assert_array_equal(
        cn.LinearityNetwork(null).subnetwork_contacts(0.6),
        cn.LinearityNetwork(s).subnetwork_contacts(0.6),
    )


def test_seeding(frames):
    s = frames[0]
    a = cn.shuffle_forces(s, seed=7)
    b = cn.shuffle_forces(s, seed=7)
    c = cn.shuffle_forces(s, seed=8)
    assert a.equals(b)
    assert not np.array_equal(a.contacts["fn"].to_numpy(), c.contacts["fn"].to_numpy())
    # Frame k draws from SeedSequence([seed, k]), whatever else is in the ensemble.
    rows = np.flatnonzero(s.network_mask())
    perm = np.random.default_rng(np.random.SeedSequence([7, 0])).permutation(rows.size)
    np.testing.assert_array_equal(
        a.contacts["fn"].to_numpy()[rows], s.contacts["fn"].to_numpy()[rows[perm]]
    )
    # A Generator is accepted; a bad seed is refused with the package's message.
    cn.shuffle_forces(s, seed=np.random.default_rng(1))
    with pytest.raises(ParameterError, match="The 'seed' parameter of shuffle_forces"):
        cn.shuffle_forces(s, seed=-1)


def test_ensembles(frames):
    ds = cn.shuffle_forces(frames, seed=2)
    assert isinstance(ds, Dataset) and len(ds) == len(frames)
    for k, (orig, null) in enumerate(zip(frames, ds, strict=True)):
        assert null.frame == orig.frame
        np.testing.assert_array_equal(_network_fn(null), _network_fn(orig))
        # Frame k of the ensemble is the single-frame shuffle with SeedSequence([seed, k]).
        rows = np.flatnonzero(orig.network_mask())
        perm = np.random.default_rng(np.random.SeedSequence([2, k])).permutation(rows.size)
        np.testing.assert_array_equal(
            null.contacts["fn"].to_numpy()[rows], orig.contacts["fn"].to_numpy()[rows[perm]]
        )
    as_list = cn.shuffle_forces(list(frames), seed=2)
    assert isinstance(as_list, list)
    assert all(x.equals(y) for x, y in zip(as_list, ds, strict=True))
    with pytest.raises(TypeError, match="shuffle_forces"):
        cn.shuffle_forces(3)


def test_no_forces_and_no_contacts():
    parts = pd.DataFrame({"id": [1, 2], "x": [0.0, 1.0], "y": [0.0, 0.0], "radius": 0.5})
    box = Box([-1, -1], [2, 1])
    bare = Snapshot.from_pandas(parts, pd.DataFrame({"i": [1], "j": [2]}), box)
    with pytest.raises(DataError, match="needs contact forces"):
        cn.shuffle_forces(bare)
    empty = Snapshot.from_pandas(parts, None, box)
    assert cn.shuffle_forces(empty).n_contacts == 0
