"""Ensembles of configurations: one protocol run per seed, final frames collected."""

from __future__ import annotations

from collections.abc import Callable, Iterable

from .._progress import progress_bar
from ..tables import Dataset, Snapshot

__all__ = ["ensemble"]


def ensemble(
    protocol: Callable[..., Dataset], seeds: Iterable[int], *, path=None, progress=None, **kwargs
) -> Dataset:
    """Run ``protocol(seed=s, **kwargs)`` for every seed; keep each run's last frame.

    Frame ``k`` of the result is the final state of the k-th seed (frame ids
    0, 1, ...); provenance lists the seeds and each run's own provenance.
    With ``path`` the frames stream to a Parquet dataset there.

    Examples
    --------
    >>> import warnings
    >>> from contactnet.dem import ensemble, isotropic_compression
    >>> with warnings.catch_warnings():  # runs this short end before rest, and say so
    ...     warnings.filterwarnings("ignore", "isotropic_compression: not at rest", RuntimeWarning)
    ...     ds = ensemble(isotropic_compression, range(2), n_particles=30, ramp_time=1.0, max_time=2.0)
    >>> ds.frames.tolist(), ds.provenance["seeds"]
    ([0, 1], [0, 1])
    """
    seeds = list(seeds)
    runs = []

    def frames():
        for k, s in enumerate(progress_bar(seeds, progress=progress, desc="ensemble", unit="run")):
            ds = protocol(seed=s, progress=False, **kwargs)
            runs.append(ds.provenance)
            last = ds[len(ds) - 1]
            yield Snapshot(
                last.particles.assign(frame=k),
                last.contacts.assign(frame=k),
                last.box,
                k,
                time=last.time,
                source=f"{last.source} seed={s}",
            )

    snaps = list(frames()) if path is None else None
    # `runs` fills while the frames are produced, before a streamed dataset writes its manifest
    prov = {
        "engine": "contactnet.dem",
        "units": "d_p = m_p = g = 1",
        "protocol": getattr(protocol, "__name__", str(protocol)),
        "seeds": seeds,
        "runs": runs,
    }
    if path is None:
        return Dataset(snaps, provenance=prov)
    out = Dataset.from_snapshots(frames(), path, provenance=prov)
    return out
