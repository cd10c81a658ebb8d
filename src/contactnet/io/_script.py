"""What a LAMMPS/LIGGGHTS input script (or its ``log.lammps`` echo) says about dump columns.

Dump headers name computed columns only as ``c_ID[k]``; their meaning is the
k-th keyword of ``compute ID``. This module reads the commands that matter:
``compute``, ``pair_style``, ``dimension`` and ``fix ... enforce2d`` (``dump_modify colname`` needs
nothing: it renames the columns in the dump header itself). A log file echoes every command, so the same
parser reads it. Variables (``${name}``) are not expanded; a command that
needs one to be understood is reported as unknown.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

from ._core import open_binary

__all__ = ["ScriptInfo", "parse_script"]

_CUTOFF_WORDS = {"cutoff"}


@dataclass
class ScriptInfo:
    """Facts collected from an input script or log."""

    path: str = ""
    computes: dict = field(default_factory=dict)  # id -> (style, [keywords])
    pair_style: str | None = None
    dimension: int | None = None
    enforce2d: bool = False

    def keywords_of(self, column: str) -> str | None:
        """The compute keyword behind a dump column ``c_ID[k]`` or ``c_ID``; None if unknown."""
        m = re.fullmatch(r"c_([A-Za-z0-9_\-]+)(?:\[(\d+)\])?", column)
        if not m or m.group(1) not in self.computes:
            return None
        _style, kws = self.computes[m.group(1)]
        k = int(m.group(2)) if m.group(2) else 1
        if m.group(2) is None and len(kws) != 1:
            return None
        return kws[k - 1] if 1 <= k <= len(kws) else None

    @property
    def is_2d(self) -> bool:
        return self.dimension == 2 or self.enforce2d


def _commands(text: str):
    pending = ""
    for raw in text.splitlines():
        line = raw.split("#", 1)[0].rstrip()
        if line.endswith("&"):
            pending += line[:-1] + " "
            continue
        line = (pending + line).strip()
        pending = ""
        if line:
            yield line.split()


def parse_script(path) -> ScriptInfo:
    """Read an input script or a log file and collect compute, pair_style and 2-D facts.

    Parameters
    ----------
    path : str or path-like
        ``in.*`` input script or ``log.lammps`` (either engine), possibly gzip.

    Returns
    -------
    ScriptInfo
    """
    with open_binary(str(path)) as f:
        text = f.read().decode("utf-8", "replace")
    info = ScriptInfo(path=str(Path(path)))
    for w in _commands(text):
        cmd = w[0]
        if cmd == "compute" and len(w) >= 4:
            cid, style = w[1], w[3]
            kws = []
            for tok in w[4:]:
                if tok in _CUTOFF_WORDS:
                    break
                kws.append(tok)
            info.computes[cid] = (style, kws)
        elif cmd == "uncompute" and len(w) >= 2:
            info.computes.pop(w[1], None)
        elif cmd == "pair_style" and len(w) >= 2:
            info.pair_style = " ".join(w[1:3]) if w[1] == "gran" else w[1]
            if w[1] == "hybrid" or w[1] == "hybrid/overlay":
                info.pair_style = " ".join(w[1:])
        elif cmd == "dimension" and len(w) >= 2 and w[1] in ("2", "3"):
            info.dimension = int(w[1])
        elif cmd == "fix" and len(w) >= 4 and w[3] == "enforce2d":
            info.enforce2d = True
    return info
