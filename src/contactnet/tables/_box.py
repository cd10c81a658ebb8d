"""Simulation box: bounds, periodicity, optional triclinic tilt."""

from __future__ import annotations

import numpy as np

from ..errors import ValidationError

__all__ = ["Box"]

_AXES = "xyz"


class Box:
    """An orthogonal or triclinic simulation box in 2 or 3 dimensions.

    Parameters
    ----------
    lo, hi : array_like of float, length ``dim``
        Lower and upper bounds along each axis, in the engine's length unit.
        For a triclinic box these are the bounds of the parallelepiped's
        un-tilted edges (LAMMPS ``xlo xhi ylo yhi zlo zhi`` without the bound
        extension of ``ITEM: BOX BOUNDS xy xz yz``).
    periodic : bool or array_like of bool, length ``dim``
        Periodicity per axis; a single bool applies to all axes.
    tilt : array_like of float, optional
        LAMMPS tilt factors ``(xy, xz, yz)`` (3-D) or ``(xy,)`` (2-D). ``None``
        or all zeros is an orthogonal box.

    Examples
    --------
    >>> box = Box([0, 0], [10, 5], periodic=[True, False])
    >>> box.minimum_image([[9.0, 1.0]])
    array([[-1.,  1.]])
    """

    __slots__ = ("_h", "_hinv", "hi", "lo", "periodic", "tilt")

    def __init__(self, lo, hi, periodic=False, tilt=None):
        lo = np.asarray(lo, dtype=np.float64).ravel()
        hi = np.asarray(hi, dtype=np.float64).ravel()
        if lo.shape != hi.shape or lo.size not in (2, 3):
            raise ValidationError(
                f"The box bounds must have 2 or 3 entries each. Got lo={lo.tolist()}, hi={hi.tolist()} instead.",
                problem="dim",
            )
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
            raise ValidationError(
                f"The box bounds must be finite. Got lo={lo.tolist()}, hi={hi.tolist()} instead.",
                problem="non_finite",
            )
        if np.any(hi <= lo):
            raise ValidationError(
                f"The box must have hi > lo on every axis. Got lo={lo.tolist()}, hi={hi.tolist()} instead.",
                problem="box",
            )
        per = np.broadcast_to(np.asarray(periodic, dtype=bool), lo.shape).copy()
        dim = lo.size
        ntilt = 1 if dim == 2 else 3
        if tilt is None:
            t = np.zeros(ntilt)
        else:
            t = np.asarray(tilt, dtype=np.float64).ravel()
            if t.size != ntilt:
                raise ValidationError(
                    f"A {dim}-D box takes {ntilt} tilt factor(s). Got {t.size} instead.",
                    problem="box",
                )
        self.lo, self.hi, self.periodic = lo, hi, per
        self.tilt = t if np.any(t != 0) else None
        lengths = hi - lo
        h = np.diag(lengths)
        if self.tilt is not None:
            h[0, 1] = t[0]
            if dim == 3:
                h[0, 2], h[1, 2] = t[1], t[2]
        self._h = h
        self._hinv = np.linalg.inv(h)
        for a in (self.lo, self.hi, self.periodic):
            a.setflags(write=False)

    @property
    def dim(self) -> int:
        """Number of dimensions, 2 or 3."""
        return self.lo.size

    @property
    def lengths(self) -> np.ndarray:
        """Edge lengths ``hi - lo`` per axis."""
        return self.hi - self.lo

    @property
    def triclinic(self) -> bool:
        """Whether the box has a non-zero tilt."""
        return self.tilt is not None

    @property
    def volume(self) -> float:
        """Volume (3-D) or area (2-D) of the box."""
        return float(np.prod(self.lengths))

    @property
    def matrix(self) -> np.ndarray:
        """Edge vectors as the columns of a ``dim x dim`` upper-triangular matrix."""
        return self._h.copy()

    def minimum_image(self, d) -> np.ndarray:
        """Apply the minimum-image convention to separation vectors.

        Parameters
        ----------
        d : array_like, shape (..., dim)
            Separation vectors ``x_j - x_i``.

        Returns
        -------
        numpy.ndarray, shape (..., dim)
            Each vector shifted by whole box vectors along the periodic axes so
            that its fractional coordinates lie in [-1/2, 1/2]. For an
            orthogonal box this is the shortest image; for a triclinic box it is
            the shortest image for separations shorter than half the smallest
            box width, which covers contacts in any valid LAMMPS box.
        """
        d = np.array(d, dtype=np.float64, copy=True)
        if d.shape[-1] != self.dim:
            raise ValidationError(
                f"Separation vectors must have {self.dim} components for this box. Got {d.shape[-1]} instead.",
                problem="dim",
            )
        if not self.periodic.any():
            return d
        if self.tilt is None:
            L = self.lengths
            p = self.periodic
            d[..., p] -= L[p] * np.round(d[..., p] / L[p])
            return d
        s = d @ self._hinv.T
        s[..., self.periodic] -= np.round(s[..., self.periodic])
        return s @ self._h.T

    def minimum_image_columns(self, d: list) -> list:
        """:meth:`minimum_image` of separations given as one 1-D array per axis.

        Parameters
        ----------
        d : list of numpy.ndarray
            ``dim`` float arrays of equal length, the components of ``x_j - x_i``;
            they are modified in place (orthogonal box) or replaced.

        Returns
        -------
        list of numpy.ndarray
            The shifted components. Column arrays avoid the slow inner loop of
            length ``dim`` that row-major ``(n, dim)`` arrays cost NumPy.
        """
        if len(d) != self.dim:
            raise ValidationError(
                f"Separation vectors must have {self.dim} components for this box. Got {len(d)} instead.",
                problem="dim",
            )
        if self.tilt is not None and self.periodic.any():
            m = self.minimum_image(np.column_stack(d))
            return [np.ascontiguousarray(m[:, k]) for k in range(self.dim)]
        L = self.lengths
        for k in np.flatnonzero(self.periodic):
            v = d[k]
            v -= L[k] * np.round(v / L[k])
        return d

    def wrap(self, x) -> np.ndarray:
        """Wrap positions into the box along the periodic axes (non-periodic axes untouched).

        Positions already inside the box are returned bit for bit, so a
        write-read round trip of wrapped coordinates is exact.
        """
        x = np.array(x, dtype=np.float64, copy=True)
        if not self.periodic.any():
            return x
        s = (x - self.lo) @ self._hinv.T
        per = self.periodic
        shift = np.zeros_like(s)
        shift[..., per] = np.floor(s[..., per])
        outside = np.any(shift != 0, axis=-1)
        if not outside.any():
            return x  # positions already inside keep their exact bits
        moved = (s[outside] - shift[outside]) @ self._h.T + self.lo
        x[outside] = moved
        return x

    def to_dict(self) -> dict:
        """The box as columns of the canonical frames table (``xlo`` ... ``periodic_z``, tilt)."""
        out = {}
        for k, a in enumerate(_AXES):
            inside = k < self.dim
            out[f"{a}lo"] = float(self.lo[k]) if inside else 0.0
            out[f"{a}hi"] = float(self.hi[k]) if inside else 0.0
            out[f"periodic_{a}"] = bool(self.periodic[k]) if inside else False
        if self.tilt is not None:
            names = ["xy"] if self.dim == 2 else ["xy", "xz", "yz"]
            out.update({n: float(v) for n, v in zip(names, self.tilt)})
        return out

    @classmethod
    def from_dict(cls, row, dim: int) -> Box:
        """Inverse of :meth:`to_dict` for a frames-table row of dimension ``dim``."""
        axes = _AXES[:dim]
        tilt = None
        names = ["xy"] if dim == 2 else ["xy", "xz", "yz"]
        vals = [row.get(n) for n in names]
        if any(v is not None and not _isnan(v) for v in vals):
            tilt = [0.0 if (v is None or _isnan(v)) else float(v) for v in vals]
        return cls(
            [row[f"{a}lo"] for a in axes],
            [row[f"{a}hi"] for a in axes],
            [bool(row[f"periodic_{a}"]) for a in axes],
            tilt=tilt,
        )

    def __eq__(self, other) -> bool:
        if not isinstance(other, Box):
            return NotImplemented
        return (
            self.dim == other.dim
            and np.array_equal(self.lo, other.lo)
            and np.array_equal(self.hi, other.hi)
            and np.array_equal(self.periodic, other.periodic)
            and (
                (self.tilt is None and other.tilt is None)
                or (
                    self.tilt is not None
                    and other.tilt is not None
                    and np.array_equal(self.tilt, other.tilt)
                )
            )
        )

    def __hash__(self):
        return hash((self.lo.tobytes(), self.hi.tobytes(), self.periodic.tobytes()))

    def __repr__(self) -> str:
        per = "".join(a for a, p in zip(_AXES, self.periodic) if p) or "none"
        s = f"Box(lo={self.lo.tolist()}, hi={self.hi.tolist()}, periodic={per}"
        if self.tilt is not None:
            s += f", tilt={self.tilt.tolist()}"
        return s + ")"


def _isnan(v) -> bool:
    try:
        return bool(np.isnan(v))
    except TypeError:
        return False
