"""Texts of the warnings and errors that name frames, shared by every layer."""

from __future__ import annotations

__all__ = ["frame_list", "no_walls_message"]


def frame_list(frames, first: int = 5) -> str:
    """``"0, 50000, 100000"``, or the first few and ``"... (12 frames)"``."""
    frames = list(frames)
    text = ", ".join(str(f) for f in frames[:first])
    return text if len(frames) <= first else f"{text}, ... ({len(frames)} frames)"


_NO_WALLS_ADVICE = (
    'Mark the walls when reading (walls={"types": [...]} or {"ids": [...]}, or walls="auto"), or give a free '
    'surface (a silo, a settled bed): cn.read(..., free_surface="auto") or "top", or '
    'Snapshot.with_free_surface("top") (or explicit sides with Snapshot.with_wall_sides), as contactnet analyze does for an open top (the grains within one mean '
    "diameter of the highest one)."
)


def _sides_text(ax: str, side: str) -> str:
    return f"either side of {ax}" if side == "both" else f"the {side} side of {ax}"


def no_walls_message(who: str, missing: dict, frames=None, n_frames: int | None = None) -> str:
    """The text of a :class:`~contactnet.errors.NoWallsWarning`.

    ``missing``: axis name -> ``"low"``/``"high"``/``"both"`` for one frame
    (``frames`` its number), or ``(axis, side) -> [frames]`` for an ensemble
    (``frames`` every frame concerned, ``n_frames`` how many frames in all).
    """
    if n_frames is None:
        where = " and ".join(_sides_text(ax, side) for ax, side in missing.items())
        return (
            f"{who}: frame {frames} has no wall particles on {where} (not periodic), so nothing can "
            f"span it and r* = -inf. {_NO_WALLS_ADVICE}"
        )
    groups = "; ".join(
        f"{_sides_text(ax, side)} in frame{'s' if len(fr) > 1 else ''} {frame_list(fr)}"
        for (ax, side), fr in missing.items()
    )
    have = "has" if len(frames) == 1 else "have"
    return (
        f"{who}: {len(frames)} of {n_frames} frames {have} no wall particles on a side of an axis that is not "
        f"periodic ({groups}), so nothing spans there and r* = -inf (P = 0 in those frames). "
        f"{_NO_WALLS_ADVICE}"
    )
