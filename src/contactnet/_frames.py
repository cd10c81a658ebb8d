"""Choosing the frames of a run: ids and ranges, the last N, and static frames.

:func:`static_frames` states per frame whether it is static (docs/api.md,
"Frame selection"); :func:`select_frames` applies ``frames=``, ``last=`` and
``static=`` in that order and says why each frame left out was left out.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["STATIC_THRESHOLDS", "parse_id_list", "select_frames", "static_frames"]

#: Default thresholds of :func:`static_frames`, per criterion.
STATIC_THRESHOLDS = {"force": 1e-2, "velocity": 1e-4}


def parse_id_list(text: str, what: str) -> list[int]:
    """``"3,5-8"`` -> ``[3, 5, 6, 7, 8]``: comma-separated integers and inclusive ranges ``a-b``.

    Raises :class:`~contactnet.errors.ParameterError` naming ``what`` (e.g.
    ``--frames``) for anything else, or a range whose end is below its start.
    """
    from .errors import ParameterError

    out: list[int] = []
    for part in (t.strip() for t in str(text).split(",")):
        if not part:
            continue
        lo, sep, hi = part.partition("-") if not part.startswith("-") else (part, "", "")
        try:
            a = int(lo)
            b = int(hi) if sep else a
        except ValueError:
            raise ParameterError(
                f"{what} must be integers and ranges a-b joined by commas (e.g. '3,5-8'). "
                f"Got {text!r} instead."
            ) from None
        if b < a:
            raise ParameterError(f"{what}: the range {part!r} ends below its start. Got {text!r}.")
        out.extend(range(a, b + 1))
    if not out:
        raise ParameterError(f"{what} names no integer. Got {text!r} instead.")
    return out


def _grain_measures(snap) -> tuple[float, float, int]:
    """(force residual, kinetic energy per unit mass, grain contacts) of one frame (NaN when absent)."""
    p = snap.particles
    grain = ~p["wall"].to_numpy()
    n_net = int(snap.network_mask().sum()) if snap.n_contacts else 0
    fcols = [c for c in ("fx", "fy", "fz")[: snap.dim] if c in p.columns]
    vcols = [c for c in ("vx", "vy", "vz")[: snap.dim] if c in p.columns]
    resid = kin = float("nan")
    if fcols and n_net and grain.any() and "fn" in snap.contacts.columns:
        fn = snap.contacts["fn"].to_numpy()[snap.network_mask()]
        f = np.stack([p[c].to_numpy() for c in fcols], axis=1)[grain]
        if np.isfinite(f).all() and np.nanmean(fn) > 0:
            resid = float(np.linalg.norm(f, axis=1).mean() / np.nanmean(fn))
    if vcols and grain.any():
        v = np.stack([p[c].to_numpy() for c in vcols], axis=1)[grain]
        if np.isfinite(v).all():
            kin = float(0.5 * (v**2).sum(axis=1).mean())
    return resid, kin, n_net


def static_frames(ds, *, threshold: float | None = None, criterion: str = "auto") -> pd.DataFrame:
    """Which frames of ``ds`` are static, and by which measure.

    Criteria (``criterion="auto"`` takes the first the particle file allows):

    * ``"force"`` (particle forces ``fx fy ...``): the force-balance residual
      ``R = mean over grains of |F_i| / <fn>``, ``F_i`` the total force on
      grain i as the engine dumps it (contacts plus body forces such as
      gravity, as in LAMMPS/LIGGGHTS ``fx fy fz``), ``<fn>`` the mean normal
      force of the frame's grain contacts. Static when ``R <= threshold``
      (default 1e-2).
    * ``"velocity"`` (velocities only): the kinetic energy per grain per unit
      mass ``K = mean over grains of |v_i|^2 / 2``, relative to the largest K
      over the frames. Static when ``K / max K <= threshold`` (default 1e-4:
      an rms speed below 1 % of the run's peak). The criterion is relative
      to the run, so it suits runs that include their moving phase: the
      frame of the largest K is never static by it.

    A frame without grain contacts is never static.

    Returns
    -------
    pandas.DataFrame
        One row per frame: ``index``, ``frame``, ``criterion``, ``value``,
        ``threshold``, ``static`` and ``reason`` (why a frame is not static).

    Raises
    ------
    DataError
        When the particles have neither forces nor velocities (or not the
        ones ``criterion`` names).
    ParameterError
        For an unknown ``criterion`` or a negative ``threshold``.
    """
    from .errors import DataError, ParameterError

    if criterion not in ("auto", "force", "velocity"):
        raise ParameterError(
            f"The 'criterion' parameter of static_frames must be 'auto', 'force' or "
            f"'velocity'. Got {criterion!r} instead."
        )
    if threshold is not None and not threshold >= 0:
        raise ParameterError(
            f"The 'threshold' parameter of static_frames must be >= 0. Got {threshold!r} instead."
        )
    rows = [(k, int(s.frame), *_grain_measures(s)) for k, s in enumerate(ds)]
    t = pd.DataFrame(rows, columns=["index", "frame", "residual", "kinetic", "n_grain_contacts"])
    has_f, has_v = t["residual"].notna().any(), t["kinetic"].notna().any()
    crit: str | None = criterion
    if crit == "auto":
        crit = "force" if has_f else "velocity" if has_v else None
    if crit is None or (crit == "force" and not has_f) or (crit == "velocity" and not has_v):
        what = (
            "particle forces (fx fy fz) and grain contacts"
            if crit == "force"
            else "particle velocities (vx vy vz)"
            if crit == "velocity"
            else "particle forces (fx fy fz) or velocities (vx vy vz)"
        )
        raise DataError(
            f"static_frames needs {what} in the particle file to tell static frames; "
            "this input has none. Choose the frames by id or --last instead."
        )
    criterion = crit
    thr = STATIC_THRESHOLDS[criterion] if threshold is None else float(threshold)
    if criterion == "force":
        value = t["residual"].to_numpy()
        label = "force-balance residual mean|F_i|/<fn>"
    else:
        kin = t["kinetic"].to_numpy()
        peak = np.nanmax(kin) if np.isfinite(kin).any() else np.nan
        value = kin / peak if peak > 0 else np.where(np.isfinite(kin), 0.0, np.nan)
        label = "kinetic energy per grain / the run's largest"
    static = np.isfinite(value) & (value <= thr) & (t["n_grain_contacts"].to_numpy() > 0)
    reason = np.where(
        t["n_grain_contacts"].to_numpy() == 0,
        "no grain contacts",
        np.where(
            ~np.isfinite(value),
            f"no {criterion} data",
            np.where(static, "", [f"moving: {label} = {v:.3g} > {thr:g}" for v in value]),
        ),
    )
    return pd.DataFrame(
        {
            "index": t["index"],
            "frame": t["frame"],
            "criterion": criterion,
            "value": value,
            "threshold": thr,
            "static": static,
            "reason": reason,
        }
    )


def select_frames(
    ds,
    *,
    frames=None,
    last: int | None = None,
    static: bool = False,
    static_threshold: float | None = None,
    static_criterion: str = "auto",
):
    """The frames of ``ds`` kept by ``frames`` (ids), then ``last`` (the last N), then ``static``.

    Returns
    -------
    (Dataset or list, dict)
        The selection (a lazy Dataset view for a Dataset), and a record:
        ``frames_used`` (ids), ``frames_left_out`` (``[{"frame", "reason"}]``)
        and ``frame_selection`` (the rules applied, in words).
    """
    from .errors import DataError, ParameterError
    from .tables import Dataset

    ids = np.asarray(
        ds.frames if isinstance(ds, Dataset) else [s.frame for s in ds], dtype=np.int64
    )
    keep = list(range(len(ids)))
    left, rules = [], []
    if frames is not None:
        want = {int(f) for f in frames}
        missing = sorted(want - set(ids.tolist()))
        if len(missing) == len(want):
            raise DataError(
                f"None of the frames asked for ({sorted(want)[:5]}) is in the input "
                f"(frame ids: {ids[:5].tolist()}{' ...' if len(ids) > 5 else ''})."
            )
        left += [(k, "not in --frames") for k in keep if ids[k] not in want]
        keep = [k for k in keep if ids[k] in want]
        rules.append(f"frame ids {sorted(want)[:5]}{' ...' if len(want) > 5 else ''}")
    if last is not None:
        if int(last) < 1:
            raise ParameterError(
                f"--last must be a positive number of frames. Got {last!r} instead."
            )
        left += [(k, f"before the last {int(last)}") for k in keep[: -int(last)]]
        keep = keep[-int(last) :]
        rules.append(f"the last {int(last)}")
    if static:
        # judged over the whole input, so the velocity criterion's reference is the run, not the selection
        st = static_frames(ds, threshold=static_threshold, criterion=static_criterion)
        ok, why = st["static"].to_numpy(), st["reason"].to_numpy()
        left += [(k, why[k]) for k in keep if not ok[k]]
        c, thr = st["criterion"].iloc[0], st["threshold"].iloc[0]
        rules.append(f"static frames ({c} criterion, threshold {thr:g}; docs/api.md)")
        keep = [k for k in keep if ok[k]]
        if not keep:
            raise DataError(
                "No frame is static by the --static criterion: "
                + "; ".join(f"frame {int(ids[k])}: {r}" for k, r in sorted(left)[:5])
            )
    record = {
        "frames_used": ids[keep].tolist(),
        "frames_left_out": [{"frame": int(ids[k]), "reason": r} for k, r in sorted(left)],
        "frame_selection": ", then ".join(rules) if rules else "all frames",
    }
    return _subset(ds, keep) if rules else ds, record


def _subset(ds, idx):
    from .tables import Dataset

    if isinstance(ds, Dataset):
        return ds.take(idx)
    seq = list(ds)
    return [seq[k] for k in idx]
