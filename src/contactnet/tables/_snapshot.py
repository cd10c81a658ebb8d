"""One frame of a DEM simulation: particles, contacts, box and walls."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd
import pyarrow as pa

from ..errors import ParameterError, ValidationError
from ._box import Box
from ._ids import IdLookup
from ._schema import CONTACTS, PARTICLES

__all__ = ["Snapshot", "free_surface_spec"]

_AXES = "xyz"
_MAX_SHOWN = 5
#: |n| must be 1 within this.
NORMAL_LENGTH_TOL = 1e-6
#: Angle (rad) allowed between a given normal and the direction of the centres.
NORMAL_ANGLE_TOL = 1e-3
#: ``wall_side`` value of a wall particle whose sides the rule of
#: :meth:`Snapshot.wall_sides` decides, in a table where other walls (virtual
#: mesh or facet walls) carry explicit bits.
WALL_SIDE_RULE = -1


def _fail(problem: str, what: str, rows, count: int, hint: str = "") -> None:
    rows = list(rows)[:_MAX_SHOWN]
    shown = ", ".join(str(r) for r in rows)
    more = ", ..." if count > len(rows) else ""
    msg = f"{what}: {count} offending row(s), first: [{shown}{more}]."
    if hint:
        msg += " " + hint
    raise ValidationError(msg, problem=problem, rows=rows, count=count)


def _axis_index(k) -> int:
    return _AXES.index(k) if isinstance(k, str) else int(k)


def free_surface_spec(free_surface, dim: int):
    """``None``, ``"auto"`` or ``{axis name: "low"/"high"}`` from a ``free_surface=`` value."""
    if free_surface is None or free_surface is False:
        return None
    if isinstance(free_surface, str):
        g = _AXES[dim - 1]
        named = {"auto": "auto", "top": {g: "high"}, "bottom": {g: "low"}}
        if free_surface in named:
            return named[free_surface]
    elif isinstance(free_surface, Mapping) and free_surface:
        out = {}
        for k, v in free_surface.items():
            ok = (
                k in _AXES[:dim] or (isinstance(k, int | np.integer) and 0 <= k < dim)
            ) and v in ("low", "high")
            if not ok:
                break
            out[_AXES[_axis_index(k)]] = v
        else:
            return out
    raise ParameterError(
        "The 'free_surface' parameter must be None, False, 'auto', 'top', 'bottom' or a mapping of axes "
        f"to 'low'/'high' such as {{'{_AXES[dim - 1]}': 'high'}}. Got {free_surface!r} instead."
    )


def _pairs(i, j, mask) -> list:
    return [(int(a), int(b)) for a, b in zip(i[mask][:_MAX_SHOWN], j[mask][:_MAX_SHOWN])]


def _pair_order(i: np.ndarray, j: np.ndarray):
    """Permutation sorting contacts by (i, j), or None when they already are sorted.

    With ids below 2^31 one int64 key ``i * (max j + 1) + j`` is sorted instead
    of ``lexsort``'s two passes (3x faster for 10^5 contacts).
    """
    if len(i) < 2:
        return None
    hi = int(max(i.max(), j.max()))
    lo = int(min(i.min(), j.min()))
    if 0 <= lo and hi < 2**31:
        key = i * (hi + 1) + j
        if np.all(key[1:] >= key[:-1]):
            return None
        return np.argsort(key, kind="stable")
    order = np.lexsort((j, i))
    return None if np.all(order[1:] > order[:-1]) else order


def _coerce_box(box) -> Box:
    if isinstance(box, Box):
        return box
    if isinstance(box, Mapping):
        dim = int(box.get("dim", 3))
        return Box.from_dict(box, dim)
    if isinstance(box, tuple | list) and len(box) in (2, 3, 4):
        return Box(*box)
    raise ValidationError(
        f"The 'box' parameter must be a contactnet.Box, a frames-table row or a (lo, hi, periodic) tuple. Got {type(box).__name__} instead.",
        problem="box",
    )


class Snapshot:
    """One frame: the particles and contacts tables, the box and the walls.

    Build one from your own arrays with :meth:`from_pandas`; readers and
    :class:`Dataset` build them for you.

    Attributes
    ----------
    particles : pandas.DataFrame
        Canonical particles table (docs/data-model.md), sorted by ``id``.
    contacts : pandas.DataFrame
        Canonical contacts table, ``i < j``, sorted by ``(i, j)``.
    box : Box
        The simulation box.
    frame : int
        Frame id (the engine's timestep, or a running index).
    time : float or None
        Simulation time, when known.
    source : str
        Where the frame came from (engine and file).
    """

    def __init__(
        self,
        particles: pd.DataFrame,
        contacts: pd.DataFrame,
        box: Box,
        frame: int = 0,
        *,
        time: float | None = None,
        source: str = "",
    ):
        # Trusted constructor: tables must already be canonical. Use from_pandas otherwise.
        self.particles = particles
        self.contacts = contacts
        self.box = box
        self.frame = int(frame)
        self.time = (
            None if time is None or (isinstance(time, float) and np.isnan(time)) else float(time)
        )
        self.source = source
        self._index_cache: tuple[np.ndarray, np.ndarray] | None = None

    # ------------------------------------------------------------------ build
    @classmethod
    def from_pandas(
        cls,
        particles: pd.DataFrame,
        contacts: pd.DataFrame | None,
        box,
        frame: int = 0,
        *,
        time: float | None = None,
        source: str = "user",
        check_normals: bool = True,
    ) -> Snapshot:
        """Build a validated snapshot from user tables.

        Parameters
        ----------
        particles : pandas.DataFrame
            Columns ``id``, ``x``, ``y`` (and ``z`` in 3-D), and ``radius`` or
            ``diameter``; optional ``type`` (default 1), ``wall`` (default
            False), ``vx vy vz fx fy fz``, ``wall_side``. Positions are
            wrapped into the box along periodic axes.
        contacts : pandas.DataFrame or None
            Columns ``i``, ``j``; optional ``nx ny nz`` (unit normal from i to
            j, computed from the positions through the minimum image when
            absent), ``fn`` and ``ft`` (force magnitudes, NaN when unknown),
            ``fx fy fz`` (force on i from j), ``overlap``, ``cx cy cz``.
            Pairs are reordered to ``i < j``, flipping the normal and the
            force vector with them.
        box : Box, mapping or tuple
            The simulation box, or arguments for :class:`Box`.
        frame : int
            Frame id.
        check_normals : bool
            Check that given normals agree with the positions within
            1e-3 rad. Turn it off for virtual wall particles whose position
            is not the contact geometry.

        Raises
        ------
        ValidationError
            On duplicate particle ids, contacts naming unknown particles,
            self-contacts, duplicate pairs, non-finite numbers, non-positive
            radii, normals of length != 1 (1e-6) or disagreeing with the
            positions (1e-3 rad), negative ``fn``, or a dimension not 2 or 3.
        """
        box = _coerce_box(box)
        frame = int(frame)
        parts = _canonical_particles(particles, box, frame)
        cons = _canonical_contacts(contacts, parts, box, frame, check_normals)
        return cls(parts, cons, box, frame, time=time, source=source)

    # ------------------------------------------------------------ properties
    @property
    def dim(self) -> int:
        """Number of dimensions, 2 or 3."""
        return self.box.dim

    @property
    def n_particles(self) -> int:
        return len(self.particles)

    @property
    def n_contacts(self) -> int:
        return len(self.contacts)

    @property
    def has_forces(self) -> bool:
        """Whether the contacts carry normal forces (``fn`` not all NaN)."""
        fn = self.contacts["fn"].to_numpy()
        return fn.size > 0 and not np.isnan(fn).all()

    @property
    def positions(self) -> np.ndarray:
        """Particle positions, shape (n_particles, dim), in particles-table order."""
        return self.particles[list(_AXES[: self.dim])].to_numpy(dtype=np.float64)

    @property
    def normals(self) -> np.ndarray:
        """Contact normals from i to j, shape (n_contacts, dim)."""
        return self.contacts[["nx", "ny", "nz"][: self.dim]].to_numpy(dtype=np.float64)

    def contact_index(self) -> tuple[np.ndarray, np.ndarray]:
        """Rows of ``i`` and ``j`` of every contact in the particles table.

        Returns
        -------
        (numpy.ndarray, numpy.ndarray)
            int64 arrays of particle row positions, one entry per contact.
        """
        if self._index_cache is None:
            ids = self.particles["id"].to_numpy()
            ri, rj = IdLookup(ids, ids_sorted=True)(
                self.contacts["i"].to_numpy(), self.contacts["j"].to_numpy()
            )
            self._index_cache = (ri, rj)
        return self._index_cache

    def network_mask(self) -> np.ndarray:
        """Contacts that enter the linearity network: all but those between two wall particles.

        Returns
        -------
        numpy.ndarray of bool, shape (n_contacts,)
            Wall-wall contacts are kept in the table (docs/data-model.md) but
            carry no load path through the packing, so no analysis counts them.
        """
        wall = self.particles["wall"].to_numpy(dtype=bool)
        ci, cj = self.contact_index()
        return ~(wall[ci] & wall[cj])

    def contact_points(self) -> np.ndarray:
        """Contact positions, shape (n_contacts, dim) (docs/definitions.md §3).

        The engine's contact point ``cx cy cz`` when the table has one; else the
        point on the line of centres midway through the overlap,
        ``x_i + (r_i - overlap/2) n``, with the overlap from the positions when
        the table has none. Wrapped into the box along periodic axes.
        """
        c = self.contacts
        cols = ["cx", "cy", "cz"][: self.dim]
        if all(k in c.columns for k in cols):
            return self.box.wrap(c[cols].to_numpy(dtype=np.float64))
        ci, cj = self.contact_index()
        x = self.positions
        r = self.particles["radius"].to_numpy()
        n = self.normals
        if "overlap" in c.columns:
            ov = c["overlap"].to_numpy(dtype=np.float64)
        else:
            dist = np.linalg.norm(self.box.minimum_image(x[cj] - x[ci]), axis=1)
            ov = r[ci] + r[cj] - dist
        return self.box.wrap(x[ci] + (r[ci] - ov / 2)[:, None] * n)

    # ----------------------------------------------------------------- walls
    def wall_sides(self) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """Particle ids on the low and high wall of each non-periodic axis.

        Returns
        -------
        dict
            ``axis -> (low_ids, high_ids)`` for every non-periodic axis. When
            the particles table has a ``wall_side`` column the sides are read
            from it (bit ``2*axis`` low, ``2*axis+1`` high), except for wall
            particles whose value is ``WALL_SIDE_RULE`` (-1): those, and all
            wall particles when there is no such column, get their sides per
            axis by this rule (docs/definitions.md §5, made robust, see Notes):

            1. only wall particles that touch a grain take part;
            2. a wall particle is a low-wall candidate when its coordinate is
               within its own radius of the lowest such coordinate on that
               axis (likewise high), so a corner particle can be on two walls;
            3. a candidate face counts only when its grains lie on its inner
               side: the mean of ``n(w->g)`` along the axis over the face's
               wall-grain contacts is at least 1/2 (at most -1/2 for a high
               face).

            Axes without such a face get empty arrays for that side.

        Notes
        -----
        docs/definitions.md §5 states rule 2 alone, over all wall particles. That puts
        a lone floor on both the low and the high side (every cluster that
        touches it would "span"), and takes the tops of side walls that
        stand above a piston for the high wall instead of the piston. Rules
        1 and 3 fix both and change nothing for a closed box of walls.
        """
        p = self.particles
        ids = p["id"].to_numpy()
        wall = p["wall"].to_numpy()
        if "wall_side" not in p.columns:
            return self._rule_sides(wall)
        bits = p["wall_side"].to_numpy().astype(np.int64)
        ruled = wall & (bits == WALL_SIDE_RULE)
        explicit = np.where(bits == WALL_SIDE_RULE, 0, bits)
        rule = self._rule_sides(ruled) if ruled.any() else {}
        out = {}
        for ax in range(self.dim):
            if self.box.periodic[ax]:
                continue
            lo = ids[(explicit >> (2 * ax)) & 1 == 1]
            hi = ids[(explicit >> (2 * ax + 1)) & 1 == 1]
            if ax in rule:
                lo, hi = np.union1d(lo, rule[ax][0]), np.union1d(hi, rule[ax][1])
            out[ax] = (lo, hi)
        return out

    def _rule_sides(self, wall: np.ndarray) -> dict:
        """The sides found by the rule of :meth:`wall_sides` among the particles ``wall``."""
        p = self.particles
        ids = p["id"].to_numpy()
        out = {}
        grain = ~p["wall"].to_numpy()
        ci, cj = self.contact_index()
        # contacts between a particle that takes part and a grain
        one = (wall[ci] & grain[cj]) | (wall[cj] & grain[ci])
        wi = wall[ci][one]
        # n points from i to j: flip it where the wall particle is j, so it runs wall -> grain
        n = np.where(wi[:, None], self.normals[one], -self.normals[one])
        wrow = np.where(wi, ci[one], cj[one])
        touching = np.unique(wrow)
        x = self.positions
        r = p["radius"].to_numpy()
        empty = ids[:0]
        for ax in range(self.dim):
            if self.box.periodic[ax]:
                continue
            if touching.size == 0:
                out[ax] = (empty, empty)
                continue
            c = x[touching, ax]
            faces = []
            for cand, sign in (
                (touching[c <= c.min() + r[touching]], 1.0),
                (touching[c >= c.max() - r[touching]], -1.0),
            ):
                on = np.isin(wrow, cand)
                inward = sign * n[on, ax].mean() if on.any() else 0.0
                faces.append(ids[cand] if inward >= 0.5 else empty)
            out[ax] = (faces[0], faces[1])
        return out

    def with_wall_sides(
        self, sides: Mapping[int | str, tuple], *, depth: float | None = None
    ) -> Snapshot:
        """Return a copy with the wall sides given explicitly.

        Parameters
        ----------
        sides : mapping
            ``axis -> (low, high)`` where axis is 0/1/2 or ``"x"/"y"/"z"`` and
            each of ``low`` and ``high`` is an array of particle ids, a slab
            ``("slab", lo, hi)`` of coordinates along that axis, or
            ``"free"``: a free surface, the grains whose centre lies within
            ``depth`` of the outermost grain on that side (docs/definitions.md
            §5). Axes not named keep the sides they had.
        depth : float, optional
            Depth of a ``"free"`` side; default one mean grain diameter.
        """
        cur = self.wall_sides()
        p = self.particles.copy()
        ids = p["id"].to_numpy()
        bits = np.zeros(len(p), dtype=np.int8)
        named = {_axis_index(k): v for k, v in sides.items()}
        named = {
            ax: tuple(
                self._free_slab(ax, side, depth)
                if isinstance(spec, str) and spec == "free"
                else spec
                for side, spec in enumerate(v)
            )
            for ax, v in named.items()
        }
        for ax, (lo_ids, hi_ids) in cur.items():
            if ax not in named:
                bits |= (np.isin(ids, lo_ids) << (2 * ax)).astype(np.int8)
                bits |= (np.isin(ids, hi_ids) << (2 * ax + 1)).astype(np.int8)
        for ax, (low, high) in named.items():
            for side, spec in ((0, low), (1, high)):
                if isinstance(spec, tuple) and len(spec) == 3 and spec[0] == "slab":
                    c = p[_AXES[ax]].to_numpy()
                    mask = (c >= spec[1]) & (c <= spec[2])
                else:
                    mask = np.isin(ids, np.asarray(spec, dtype=np.int64))
                bits |= (mask.astype(np.int8) << (2 * ax + side)).astype(np.int8)
        p["wall_side"] = bits
        return Snapshot(p, self.contacts, self.box, self.frame, time=self.time, source=self.source)

    # ---------------------------------------------------------- free surfaces
    def _free_slab(self, ax: int, side: int, depth: float | None) -> tuple:
        """``("slab", lo, hi)``: the grains within ``depth`` of the outermost grain on ``side`` of ``ax``."""
        p = self.particles
        grain = ~p["wall"].to_numpy()
        if not grain.any():
            return ("slab", np.inf, -np.inf)  # no grains: an empty side
        d = 2 * float(p["radius"].to_numpy()[grain].mean()) if depth is None else float(depth)
        c = p[_AXES[ax]].to_numpy()[grain]
        return ("slab", c.max() - d, c.max()) if side else ("slab", c.min(), c.min() + d)

    def free_surfaces(self, free_surface="auto") -> dict[str, str]:
        """The free surfaces that ``free_surface`` names for this frame: ``{axis: "low"/"high"}``.

        Parameters
        ----------
        free_surface : None, False, "auto", "top", "bottom" or mapping
            ``None``/``False``: none. ``"top"``: the high side of the gravity
            axis (the last axis: z in 3-D, y in 2-D); ``"bottom"`` its low side.
            A mapping ``{"z": "high"}`` names axes and sides (``"low"``,
            ``"high"``). ``"auto"``: a gravity-settled bed — the gravity axis
            is not periodic, has wall particles on its low side (a floor,
            :meth:`wall_sides`) and none on its high side — gets a free top;
            any other frame gets none (docs/definitions.md §5).
        """
        spec = free_surface_spec(free_surface, self.dim)
        if spec is None or not (~self.particles["wall"].to_numpy()).any():
            return {}
        sides = self.wall_sides()
        g = self.dim - 1
        if spec == "auto":
            if g in sides and len(sides[g][0]) and not len(sides[g][1]):
                return {_AXES[g]: "high"}
            return {}
        for a in spec:
            if self.box.periodic[_AXES.index(a)]:
                raise ParameterError(
                    f"The 'free_surface' parameter names axis {a!r}, which is periodic "
                    "(a periodic axis has no sides)."
                )
        return spec

    def with_free_surface(self, free_surface="auto", *, depth: float | None = None) -> Snapshot:
        """A copy whose free surfaces (:meth:`free_surfaces`) are wall sides; ``self`` when there are none.

        A free surface is the grains whose centre lies within ``depth``
        (default one mean grain diameter) of the outermost grain on that side;
        it replaces whatever wall particles that side had. The other sides
        keep theirs.
        """
        free = self.free_surfaces(free_surface)
        if not free:
            return self
        cur = self.wall_sides()
        sides: dict[int | str, tuple] = {}
        for a, side in free.items():
            lo, hi = cur.get(_AXES.index(a), (self.particles["id"].to_numpy()[:0],) * 2)
            sides[a] = ("free", hi) if side == "low" else (lo, "free")
        return self.with_wall_sides(sides, depth=depth)

    # ------------------------------------------------------------ conversion
    def frame_row(self) -> dict:
        """This frame's row of the canonical frames table."""
        row = {"frame": self.frame, "dim": self.dim, **self.box.to_dict(), "source": self.source}
        if self.time is not None:
            row["time"] = self.time
        return row

    def to_arrow(self) -> tuple[pa.Table, pa.Table]:
        """The particles and contacts tables as Arrow tables in the canonical schema."""
        return (_to_arrow(self.particles, PARTICLES), _to_arrow(self.contacts, CONTACTS))

    @classmethod
    def from_arrow(cls, frame_row: Mapping, particles: pa.Table, contacts: pa.Table) -> Snapshot:
        """Rebuild a snapshot from a frames-table row and canonical Arrow tables (no validation)."""
        return cls._from_row(
            frame_row, _from_arrow(particles, PARTICLES), _from_arrow(contacts, CONTACTS)
        )

    @classmethod
    def _from_row(
        cls,
        frame_row: Mapping,
        particles: pd.DataFrame,
        contacts: pd.DataFrame,
        box: Box | None = None,
    ) -> Snapshot:
        """A snapshot of canonical tables and a frames-table row (box, frame, time, source).

        ``box``, when given, is the row's box already built (Boxes are never
        modified, so frames with equal boxes may share one).
        """
        dim = int(frame_row["dim"])
        return cls(
            particles,
            contacts,
            Box.from_dict(frame_row, dim) if box is None else box,
            int(frame_row["frame"]),
            time=frame_row.get("time"),
            source=frame_row.get("source") or "",
        )

    def to_mdanalysis(self):
        """The particles as an ``MDAnalysis.Universe``, for work that continues in MDAnalysis.

        Positions ``x y z`` (the snapshot's coordinates; MDAnalysis keeps no box
        origin, so ``box.lo`` is dropped), ``ids``, ``types`` (as strings),
        ``radii``, velocities and forces when the particles table has them,
        the box as ``dimensions`` (a 2-D box gets a z edge of 2 max(radius)),
        and the frame as ``ts.data["step"]``. Contacts and wall flags are not
        carried. Needs MDAnalysis (``pip install "contactnet[mdanalysis]"``);
        see docs/positions-only.md.
        """
        from ._mdanalysis import to_mdanalysis

        return to_mdanalysis(self)

    def validate(self) -> Snapshot:
        """Run every check of :meth:`from_pandas` on this snapshot; return it."""
        Snapshot.from_pandas(self.particles, self.contacts, self.box, self.frame)
        return self

    def equals(self, other: Snapshot) -> bool:
        """Whether both snapshots have equal tables (values and dtypes), box and metadata."""
        return (
            isinstance(other, Snapshot)
            and self.frame == other.frame
            and self.box == other.box
            and self.time == other.time
            and self.source == other.source
            and self.particles.equals(other.particles)
            and list(self.particles.dtypes) == list(other.particles.dtypes)
            and self.contacts.equals(other.contacts)
            and list(self.contacts.dtypes) == list(other.contacts.dtypes)
        )

    def __repr__(self) -> str:
        per = "".join(a for a, p in zip(_AXES, self.box.periodic) if p) or "none"
        nw = int(self.particles["wall"].sum())
        return (
            f"<Snapshot frame={self.frame} dim={self.dim} particles={self.n_particles} "
            f"(walls {nw}) contacts={self.n_contacts} periodic={per}>"
        )


# ---------------------------------------------------------------- helpers
def _to_arrow(df: pd.DataFrame, spec) -> pa.Table:
    # Column by column rather than pa.Table.from_pandas: for a frame of a few thousand rows,
    # from_pandas spends most of its time starting a thread pool (8x slower in
    # benchmarks/bench_readers.py's ingest). NaN becomes null, as from_pandas does; a float
    # column without NaN (nearly all) is wrapped without a copy or a null scan.
    schema = spec.schema([c for c in df.columns if c in spec.optional])
    columns = dict(df.items())  # one pass: pandas' per-name column lookup costs more
    arrays = []
    for f in schema:
        a = columns[f.name].to_numpy()
        nan = a.dtype.kind == "f" and bool(np.isnan(a).any())
        arrays.append(pa.array(a, type=f.type, mask=np.isnan(a) if nan else None))
    return pa.Table.from_arrays(arrays, schema=schema)


def _from_arrow(table: pa.Table, spec, *, owned: bool = False) -> pd.DataFrame:
    """A canonical table of ``spec`` from Arrow: one pandas block per column, all writable.

    pyarrow's zero-copy conversion gives read-only arrays, and pandas then
    refuses ``df.loc[k, "fn"] = v`` once no other view of them is alive
    (pandas-dev/pandas#62144). ``owned``: ``table`` was just decoded here and
    nothing else holds it, so a column of numbers without nulls in one chunk
    becomes a writable view of its Arrow buffer, without a copy (the buffer
    outlives the table as long as the array does). Other columns, and every
    column of a table someone else holds (``Snapshot.from_arrow``), are
    copied.
    """
    names = table.column_names
    cols = [c for c in spec.columns if c in names]
    out = {}
    for c in cols:
        col = table.column(c)
        arr = None
        if owned and col.num_chunks == 1 and col.null_count == 0 and len(col):
            chunk = col.chunk(0)
            t = chunk.type
            data = chunk.buffers()[1]
            if (pa.types.is_integer(t) or pa.types.is_floating(t)) and data.is_mutable:
                arr = np.frombuffer(data, dtype=t.to_pandas_dtype())
                arr = arr[chunk.offset : chunk.offset + len(chunk)]
        if arr is None:
            arr = col.to_numpy()
            if not arr.flags.writeable:
                arr = arr.copy()
        want = spec.types[c].to_pandas_dtype()
        # Arrow nulls in an all-null float column, or an empty table, can come back with
        # other dtypes
        out[c] = arr if arr.dtype == want else arr.astype(want)
    return pd.DataFrame(out, copy=False)


def _empty_frame(spec, present=()) -> pd.DataFrame:
    cols = list(spec.required) + [c for c in spec.optional if c in present]
    return pd.DataFrame({c: np.empty(0, dtype=spec.types[c].to_pandas_dtype()) for c in cols})


def _columns(table) -> dict:
    """Column name -> 1-D NumPy array of a DataFrame or a mapping of arrays (no copies)."""
    if isinstance(table, pd.DataFrame):
        return {c: table[c].to_numpy() for c in table.columns}
    if isinstance(table, Mapping):
        out = {str(k): np.asarray(v) for k, v in table.items()}
        lengths = {len(v) for v in out.values() if v.ndim == 1}
        if len(lengths) > 1 or any(v.ndim != 1 for v in out.values()):
            # let pandas explain ragged or nested input the way it always has
            return _columns(pd.DataFrame(table))
        return out
    return _columns(pd.DataFrame(table))


def _owned(out: dict) -> pd.DataFrame:
    """A DataFrame of these columns without consolidating them into 2-D blocks.

    A column that is still a view of the caller's memory is copied, so later
    edits of the caller's tables never reach the snapshot.
    """
    return pd.DataFrame(
        {k: v if v.flags.owndata else v.copy() for k, v in out.items()}, copy=False
    )


def _check_finite(cols: dict, names, keys, what: str) -> None:
    for c in names:
        v = np.asarray(cols[c], dtype=np.float64)
        if np.isfinite(v.sum()):
            continue  # the common case in one pass; an overflowing sum falls through
        bad = ~np.isfinite(v)
        if bad.any():
            rows = (
                list(zip(*(keys[k][bad][:_MAX_SHOWN].tolist() for k in keys), strict=True))
                if len(keys) > 1
                else next(iter(keys.values()))[bad][:_MAX_SHOWN].tolist()
            )
            rows = [tuple(int(x) for x in r) if isinstance(r, tuple) else int(r) for r in rows]
            _fail(
                "non_finite",
                f"{what} has non-finite values in column '{c}'",
                rows,
                int(bad.sum()),
                "Every number must be finite.",
            )


def _canonical_particles(particles, box: Box, frame: int) -> pd.DataFrame:
    p = _columns(particles)
    dim = box.dim
    need = ["id", *_AXES[:dim]]
    missing = [c for c in need if c not in p]
    if "radius" not in p and "diameter" not in p:
        missing.append("radius (or diameter)")
    if missing:
        raise ValidationError(
            f"The particles table is missing required column(s) {missing}. It has {list(p)}.",
            problem="missing_columns",
            rows=missing,
            count=len(missing),
        )
    n = len(p["id"])
    ids = p["id"]
    if n and not np.issubdtype(ids.dtype, np.integer):
        idf = ids.astype(np.float64)
        if not (np.all(np.isfinite(idf)) and np.all(idf == np.round(idf))):
            bad = ~(np.isfinite(idf) & (idf == np.round(idf)))
            _fail(
                "non_integer_ids",
                "The particles table has ids that are not whole numbers",
                ids[bad][:_MAX_SHOWN],
                int(bad.sum()),
            )
    ids = ids.astype(np.int64, copy=False)
    out = {"frame": np.full(n, frame, dtype=np.int64), "id": ids}
    out["type"] = (p["type"] if "type" in p else np.ones(n)).astype(np.int32, copy=False)
    for a in _AXES[:dim]:
        out[a] = p[a].astype(np.float64, copy=False)
    if dim == 2:
        out["z"] = p["z"].astype(np.float64, copy=False) if "z" in p else np.zeros(n)
    out["radius"] = (
        p["radius"].astype(np.float64, copy=False)
        if "radius" in p
        else p["diameter"].astype(np.float64) / 2
    )
    out["wall"] = p["wall"].astype(bool, copy=False) if "wall" in p else np.zeros(n, bool)
    for c in ("vx", "vy", "vz", "fx", "fy", "fz"):
        if c in p:
            out[c] = p[c].astype(np.float64, copy=False)
    if "wall_side" in p:
        out["wall_side"] = p["wall_side"].astype(np.int8, copy=False)

    float_cols = [c for c, v in out.items() if v.dtype == np.float64]
    _check_finite(out, float_cols, {"id": ids}, "The particles table")
    # reorder the arrays, not a DataFrame (which would copy every column twice)
    if n > 1 and not np.all(ids[1:] > ids[:-1]):
        order = np.argsort(ids, kind="stable")
        out = {k: v[order] for k, v in out.items()}
    sid = out["id"]
    dup = np.zeros(len(sid), bool)
    if len(sid) > 1:
        dup[1:] = sid[1:] == sid[:-1]
    if dup.any():
        _fail(
            "duplicate_ids",
            "The particles table has duplicate ids",
            np.unique(sid[dup]),
            len(np.unique(sid[dup])),
            "Each id must appear once per frame.",
        )
    rad = out["radius"]
    bad = rad <= 0
    if bad.any():
        _fail(
            "radius",
            "The particles table has non-positive radii",
            sid[bad],
            int(bad.sum()),
            "Every radius must be > 0.",
        )
    if box.periodic.any() or box.triclinic:
        wrapped = box.wrap(np.column_stack([out[a] for a in _AXES[:dim]]))
        for k, a in enumerate(_AXES[:dim]):
            if box.periodic[k] or box.triclinic:
                out[a] = np.ascontiguousarray(wrapped[:, k])
    return _owned(out)


def _canonical_contacts(
    contacts, parts: pd.DataFrame, box: Box, frame: int, check_normals: bool
) -> pd.DataFrame:
    dim = box.dim
    if contacts is None:
        return _empty_frame(CONTACTS)
    c = _columns(contacts)
    missing = [k for k in ("i", "j") if k not in c]
    if missing:
        raise ValidationError(
            f"The contacts table is missing required column(s) {missing}. It has {list(c)}.",
            problem="missing_columns",
            rows=missing,
            count=len(missing),
        )
    m = len(c["i"])
    present_opt = [k for k in CONTACTS.optional if k in c]
    if m == 0:
        return _empty_frame(CONTACTS, present_opt)
    i = c["i"]
    j = c["j"]
    for name, arr in (("i", i), ("j", j)):
        if not np.issubdtype(arr.dtype, np.integer):
            f = arr.astype(np.float64)
            bad = ~(np.isfinite(f) & (f == np.round(f)))
            if bad.any():
                _fail(
                    "non_integer_ids",
                    f"The contacts table has '{name}' values that are not whole numbers",
                    arr[bad][:_MAX_SHOWN],
                    int(bad.sum()),
                )
    i = i.astype(np.int64, copy=False)
    j = j.astype(np.int64, copy=False)
    ids = parts["id"].to_numpy()
    pos_i, pos_j = IdLookup(ids, ids_sorted=True)(i, j)
    unknown = (pos_i < 0) | (pos_j < 0)
    if unknown.any():
        _fail(
            "unknown_particles",
            "The contacts table names particles that do not exist (i, j)",
            _pairs(i, j, unknown),
            int(unknown.sum()),
            "Every i and j must be an id in the particles table of the same frame.",
        )
    self_c = i == j
    if self_c.any():
        _fail(
            "self_contacts",
            "The contacts table has self-contacts (i == j)",
            _pairs(i, j, self_c),
            int(self_c.sum()),
            "A particle cannot touch itself.",
        )

    out: dict[str, np.ndarray] = {"frame": np.full(m, frame, dtype=np.int64)}
    flip = i > j
    si, sj = np.where(flip, j, i), np.where(flip, i, j)
    pi = np.where(flip, pos_j, pos_i)
    pj = np.where(flip, pos_i, pos_j)
    sign = np.where(flip, -1.0, 1.0)
    # Canonical (i, j) order is fixed first and every input column is gathered once
    # through it: the derived columns then come out sorted (reordering the finished
    # columns instead copied each of them once more).
    order = _pair_order(si, sj)
    if order is None:

        def take(v):
            return v
    else:

        def take(v):
            return v[order]

        si, sj, pi, pj, sign = (v[order] for v in (si, sj, pi, pj, sign))
    out["i"], out["j"] = si, sj
    keys = {"i": si, "j": sj}

    # one 1-D array per axis: NumPy is several times faster on these than on (m, dim) rows
    d = []
    for a in _AXES[:dim]:
        x = parts[a].to_numpy()
        d.append(x[pj] - x[pi])
    d = box.minimum_image_columns(d)
    dist = np.sqrt(sum(v * v for v in d))
    ncols = ["nx", "ny", "nz"][:dim]
    if all(k in c for k in ncols):
        n = [take(c[k].astype(np.float64, copy=False)) * sign for k in ncols]
        _check_finite(dict(zip(ncols, n, strict=True)), ncols, keys, "The contacts table")
        length = np.sqrt(sum(v * v for v in n))
        bad = np.abs(length - 1.0) > NORMAL_LENGTH_TOL
        if bad.any():
            _fail(
                "normal_length",
                "The contacts table has normals whose length is not 1 within 1e-6 (i, j)",
                _pairs(out["i"], out["j"], bad),
                int(bad.sum()),
                "Normals must be unit vectors from i to j.",
            )
        if check_normals:
            with np.errstate(invalid="ignore", divide="ignore"):
                cosang = sum(a * b for a, b in zip(n, d, strict=True)) / (dist * length)
            ang = np.arccos(np.clip(cosang, -1.0, 1.0))
            bad = ~(ang <= NORMAL_ANGLE_TOL)
            if bad.any():
                _fail(
                    "normal_direction",
                    "The contacts table has normals that disagree with the particle positions by more than 1e-3 rad after minimum image (i, j)",
                    _pairs(out["i"], out["j"], bad),
                    int(bad.sum()),
                    "The normal must point from i to j; pass check_normals=False for virtual wall particles.",
                )
    else:
        bad = dist == 0
        if bad.any():
            _fail(
                "coincident",
                "The contacts table has pairs at zero distance, whose normal is undefined (i, j)",
                _pairs(out["i"], out["j"], bad),
                int(bad.sum()),
            )
        n = [np.asarray(v / dist, dtype=np.float64) for v in d]
    for q, k in enumerate(["nx", "ny", "nz"]):
        out[k] = n[q] if q < dim else np.zeros(m)

    for k in ("fn", "ft"):
        out[k] = take(c[k].astype(np.float64, copy=False)) if k in c else np.full(m, np.nan)
    for k in ("fx", "fy", "fz"):
        if k in c:
            out[k] = take(c[k].astype(np.float64, copy=False)) * sign
    for k in ("overlap", "cx", "cy", "cz"):
        if k in c:
            out[k] = take(c[k].astype(np.float64, copy=False))
    if "wall_side" in c:
        out["wall_side"] = take(c["wall_side"].astype(np.int8, copy=False))
    # Checks on the plain arrays; the DataFrame is built once, at the end.
    _check_finite(
        out,
        [k for k, v in out.items() if v.dtype == np.float64 and k not in ("fn", "ft")],
        keys,
        "The contacts table",
    )
    for k in ("fn", "ft"):
        v = out[k]
        if np.isfinite(v.sum()):
            bad = None
        elif np.isnan(v).all():
            continue  # no forces in this source: documented all-NaN column
        else:
            bad = ~np.isfinite(v)
        if bad is not None and bad.any():
            _fail(
                "non_finite",
                f"The contacts table has non-finite values in column '{k}' (i, j)",
                _pairs(si, sj, bad),
                int(bad.sum()),
                "Forces must be finite in every row, or NaN in every row when unknown.",
            )
        neg = v < 0
        if neg.any():
            _fail(
                "negative_force",
                f"The contacts table has negative '{k}' (i, j)",
                _pairs(si, sj, neg),
                int(neg.sum()),
                f"'{k}' is a magnitude: compressive normal forces are >= 0.",
            )

    dup = np.zeros(m, bool)
    dup[1:] = (si[1:] == si[:-1]) & (sj[1:] == sj[:-1])
    if dup.any():
        _fail(
            "duplicate_pairs",
            "The contacts table lists the same pair more than once (i, j)",
            _pairs(si, sj, dup),
            int(dup.sum()),
            "Each contact must appear once, in either order.",
        )
    return _owned(out)
