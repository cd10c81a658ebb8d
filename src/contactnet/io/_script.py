"""What a LAMMPS/LIGGGHTS input script (or its ``log.lammps`` echo) says about dump columns.

Dump headers name computed columns only as ``c_ID[k]``; their meaning is the
k-th keyword of ``compute ID``. This module reads the commands that matter:
``compute``, ``pair_style``, ``dimension`` and ``fix ... enforce2d`` (``dump_modify colname`` needs
nothing: it renames the columns in the dump header itself).

An input script is followed as LAMMPS would run it, as far as that can be
done without running it:

* ``variable NAME index|string|equal|loop ...`` are kept and ``${NAME}``,
  ``$x`` and ``$(expr)`` substituted outside quotes; ``equal`` formulas are
  evaluated by a small arithmetic parser (numbers, ``+ - * / % ^``,
  comparisons, ``&& || !``, ``v_NAME``, a few math functions), never by
  ``eval``; anything else (thermo keywords, computes, atom values) leaves
  the variable unknown.
* ``include FILE`` is followed relative to the script's folder.
* ``if "cond" then "cmd" ... elif ... else ...``: the branch the condition
  selects when it can be evaluated, otherwise every branch (a compute that
  the branches define differently is reported, not guessed).

A log file echoes every executed command (after substitution, and the
commands of ``include`` files and ``if`` branches), so it is read line by
line without following ``include``/``if``: it is the surer source.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field
from pathlib import Path

from ._core import Where, open_binary

__all__ = ["ScriptInfo", "evaluate", "parse_script", "script_engine"]

_CUTOFF_WORDS = {"cutoff"}
_MAX_INCLUDE = 16
FMT_SCRIPT = "input script"


@dataclass
class ScriptInfo:
    """Facts collected from an input script or log."""

    path: str = ""
    computes: dict = field(default_factory=dict)  # id -> (style, [keywords])
    pair_style: str | None = None
    dimension: int | None = None
    enforce2d: bool = False
    is_log: bool = False
    banner: str | None = None  # "LAMMPS" / "LIGGGHTS" from a log's first line
    notes: list = field(default_factory=list)  # what could not be followed, for error messages
    ambiguous: dict = field(default_factory=dict)  # id -> text: branches disagree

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

    def not_found(self, cid: str) -> str:
        """Why ``compute cid`` is unknown, and what to pass instead."""
        name = Path(self.path).name
        if cid in self.ambiguous:
            msg = (
                f"compute '{cid}' is defined differently in the branches of {self.ambiguous[cid]}"
            )
        else:
            msg = f"compute '{cid}' is not found in {name}"
        if self.notes:
            msg += " (" + "; ".join(self.notes) + ")"
        if not self.is_log:
            msg += "; pass the log.lammps of the run instead, which lists the executed commands"
        return msg


# ---------------------------------------------------------------- arithmetic
class _Unknown(Exception):
    """A formula or condition that cannot be evaluated without running the engine."""


_TOKEN = re.compile(
    r"\s*(?:(?P<num>\d+\.?\d*(?:[eE][-+]?\d+)?|\.\d+(?:[eE][-+]?\d+)?)"
    r"|(?P<op>&&|\|\||==|!=|<=|>=|[-+*/%^()<>!,])"
    r"|(?P<word>[A-Za-z_][A-Za-z0-9_./\-]*))"
)
_FUNCS = {
    "sqrt": math.sqrt, "exp": math.exp, "ln": math.log, "log": math.log10, "abs": abs,
    "floor": math.floor, "ceil": math.ceil, "round": round, "sin": math.sin, "cos": math.cos,
    "tan": math.tan,
}  # fmt: skip
_CONST = {"PI": math.pi, "version": None}


def _tokens(text: str) -> list:
    out, pos = [], 0
    text = text.strip()
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise _Unknown(text)
        pos = m.end()
        kind = m.lastgroup
        assert kind is not None  # every alternative of _TOKEN is a named group
        out.append((kind, m.group(kind)))
    return out


class _Expr:
    """Recursive descent over LAMMPS's equal-style precedence (``^`` binds tightest)."""

    _LEVELS = (("||",), ("&&",), ("==", "!="), ("<", "<=", ">", ">="), ("+", "-"), ("*", "/", "%"))

    def __init__(self, toks, lookup):
        self.t, self.k, self.lookup = toks, 0, lookup

    def peek(self):
        return self.t[self.k] if self.k < len(self.t) else (None, None)

    def take(self):
        tok = self.peek()
        self.k += 1
        return tok

    def parse(self):
        v = self.binary(0)
        if self.k != len(self.t):
            raise _Unknown("trailing tokens")
        return v

    def binary(self, level):
        if level == len(self._LEVELS):
            return self.power()
        left = self.binary(level + 1)
        while self.peek()[0] == "op" and self.peek()[1] in self._LEVELS[level]:
            op = self.take()[1]
            right = self.binary(level + 1)
            left = _apply(op, left, right)
        return left

    def power(self):
        base = self.unary()
        if self.peek() == ("op", "^"):
            self.take()
            exp = self.power()
            if isinstance(base, str) or isinstance(exp, str):
                raise _Unknown("^ of a word")
            try:
                return float(base) ** float(exp)
            except (OverflowError, ZeroDivisionError, ValueError):
                raise _Unknown("^") from None
        return base

    def unary(self):
        kind, val = self.peek()
        if kind == "op" and val in ("-", "!", "+"):
            self.take()
            v = self.unary()
            if isinstance(v, str):
                raise _Unknown("unary on a word")
            return -v if val == "-" else (float(v == 0) if val == "!" else v)
        return self.atom()

    def atom(self):
        kind, val = self.take()
        if kind == "num":
            return float(val)
        if kind == "op" and val == "(":
            v = self.binary(0)
            if self.take() != ("op", ")"):
                raise _Unknown("(")
            return v
        if kind == "word":
            if self.peek() == ("op", "(") and val in _FUNCS:
                self.take()
                arg = self.binary(0)
                if self.take() != ("op", ")") or isinstance(arg, str):
                    raise _Unknown(val)
                try:
                    return float(_FUNCS[val](arg))
                except (ValueError, OverflowError):
                    raise _Unknown(val) from None
            if val.startswith("v_"):
                v = self.lookup(val[2:])
                try:
                    return float(v)
                except ValueError:
                    return v
            if _CONST.get(val) is not None:
                return _CONST[val]
            return val  # a bare word: compared as a string in if conditions, else unknown
        raise _Unknown(str(val))


def _apply(op, a, b):
    if op in ("==", "!="):
        if isinstance(a, str) or isinstance(b, str):
            same = str(a) == str(b)
        else:
            same = a == b
        return float(same if op == "==" else not same)
    if isinstance(a, str) or isinstance(b, str):
        raise _Unknown(f"{a} {op} {b}")  # thermo keywords (step, time, ...) need the run
    if op == "||":
        return float(a != 0 or b != 0)
    if op == "&&":
        return float(a != 0 and b != 0)
    if op in ("<", "<=", ">", ">="):
        return float({"<": a < b, "<=": a <= b, ">": a > b, ">=": a >= b}[op])
    if op == "+":
        return a + b
    if op == "-":
        return a - b
    if op == "*":
        return a * b
    if b == 0:
        raise _Unknown("division by zero")
    return a / b if op == "/" else math.fmod(a, b)


def evaluate(text: str, lookup=lambda name: _unknown(name)) -> float | str:
    """Value of a LAMMPS equal-style formula or ``if`` condition; raises ``LookupError``
    when it needs what only the run knows (thermo keywords, computes, atoms)."""
    try:
        return _Expr(_tokens(text), lookup).parse()
    except _Unknown as e:
        raise LookupError(str(e)) from None


def _unknown(name):
    raise _Unknown(name)


def _number(v: float) -> str:
    """An equal-style value as LAMMPS prints it (``%.15g``; 4.0 -> "4")."""
    return f"{v:.15g}"


# ---------------------------------------------------------------- commands
def _lines(text: str):
    """(first line number, command text) with ``&`` continuations joined and comments cut."""
    pending, start = "", None
    for n, raw in enumerate(text.splitlines(), 1):
        line = _cut_comment(raw).rstrip()
        if start is None:
            start = n
        if line.endswith("&"):
            pending += line[:-1] + " "
            continue
        line = (pending + line).strip()
        pending = ""
        if line:
            yield start, line
        start = None
    if pending.strip():
        yield start, pending.strip()


def _cut_comment(line: str) -> str:
    quote = None
    for k, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return line[:k]
    return line


def _words(line: str, where: Where) -> list[str]:
    """Split on blanks; a quoted run ("..." or '...') is one word without its quotes."""
    out, k, n = [], 0, len(line)
    while k < n:
        if line[k].isspace():
            k += 1
            continue
        if line.startswith('"""', k):
            end = line.find('"""', k + 3)
            if end < 0:
                raise where.error('unterminated """ quote')
            out.append(line[k + 3 : end])
            k = end + 3
        elif line[k] in "\"'":
            end = line.find(line[k], k + 1)
            if end < 0:
                raise where.error(
                    f"unterminated {line[k]} quote in '{line[:60]}'; expected a closing {line[k]}"
                )
            out.append(line[k + 1 : end])
            k = end + 1
        else:
            end = k
            while end < n and not line[end].isspace():
                end += 1
            out.append(line[k:end])
            k = end
    return out


class _Runner:
    def __init__(self, info: ScriptInfo):
        self.info = info
        self.vars: dict[str, tuple[str, str]] = {}  # name -> (style, text)
        self.busy: set[str] = set()

    # variables ---------------------------------------------------------
    def value(self, name: str) -> str:
        if name not in self.vars or name in self.busy:
            raise _Unknown(name)
        style, text = self.vars[name]
        if style != "equal":
            return text
        self.busy.add(name)
        try:
            return _number(float(self._eval(self.substitute(text, strict=True))))
        except (ValueError, TypeError):
            raise _Unknown(name) from None
        finally:
            self.busy.discard(name)

    def _eval(self, text: str):
        return _Expr(_tokens(text), self.value).parse()

    def substitute(self, line: str, strict: bool = False) -> str:
        """``${name}``, ``$x`` and ``$(expr)`` outside quotes; unknown ones are left as written."""
        out, k, quote = [], 0, None
        while k < len(line):
            ch = line[k]
            if quote:
                if ch == quote:
                    quote = None
                out.append(ch)
                k += 1
                continue
            if ch in "\"'":
                quote = ch
            if ch != "$" or k + 1 >= len(line):
                out.append(ch)
                k += 1
                continue
            nxt = line[k + 1]
            if nxt in "{(":
                close = line.find("}" if nxt == "{" else ")", k + 2)
                if nxt == "(":  # $(expr) may nest parentheses
                    close = _matching(line, k + 1)
                if close < 0:
                    out.append(ch)
                    k += 1
                    continue
                body, end = line[k + 2 : close], close + 1
            else:
                body, end = nxt, k + 2
            try:
                rep = (
                    _number(float(self._eval(self.substitute(body, strict=True))))
                    if nxt == "("
                    else self.value(body)
                )
            except (_Unknown, ValueError, TypeError):
                if strict:
                    raise _Unknown(body) from None
                rep = line[k:end]
            out.append(rep)
            k = end
        return "".join(out)

    def define(self, w: list[str]) -> None:
        if len(w) < 3:
            return
        name, style, args = w[1], w[2], w[3:]
        if style == "delete":
            self.vars.pop(name, None)
        elif style in ("index", "loop", "world", "universe", "uloop"):
            if name not in self.vars and args:  # index: the first definition wins
                first = "1" if style in ("loop", "uloop") and args[0].isdigit() else args[0]
                self.vars[name] = ("string", first)
        elif style in ("string", "equal", "format", "getenv", "file", "python", "internal"):
            if style == "string" and args:
                self.vars[name] = ("string", " ".join(args))
            elif style == "equal" and args:
                self.vars[name] = ("equal", " ".join(args))
            else:
                self.vars.pop(name, None)
        # atom, vector, atomfile, ...: not substitutable with ${}; nothing to keep

    # commands ------------------------------------------------------------
    def run(self, text: str, path: Path, depth: int) -> None:
        for n, line in _lines(text):
            self.command(line, path, n, depth)

    def command(self, line: str, path: Path, n: int, depth: int) -> None:
        where = Where(str(path), FMT_SCRIPT, line=n)
        w = _words(self.substitute(line), where)
        if not w:
            return
        cmd, info = w[0], self.info
        if cmd == "variable":
            self.define(w)
        elif cmd == "include" and len(w) >= 2 and not info.is_log:
            self.include(w[1], path, where, depth)
        elif cmd == "if" and not info.is_log:
            self.branches(w, path, n, depth, where)
        elif cmd == "compute" and len(w) >= 4:
            kws = []
            for tok in w[4:]:
                if tok in _CUTOFF_WORDS:
                    break
                kws.append(tok)
            info.computes[w[1]] = (w[3], kws)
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

    def include(self, name: str, path: Path, where: Where, depth: int) -> None:
        target = Path(name) if Path(name).is_absolute() else path.parent / name
        if "$" in name:
            self.info.notes.append(
                f"include {name} at {path.name} line {where.line} names an unknown variable"
            )
            return
        if depth >= _MAX_INCLUDE:
            raise where.error(
                f"include {name}: more than {_MAX_INCLUDE} nested includes (a file that includes "
                "itself?); expected a finite chain of include files"
            )
        if not target.is_file():
            self.info.notes.append(
                f"include {name} at {path.name} line {where.line}: no file {target}"
            )
            return
        self.run(_read_text(target), target, depth + 1)

    def branches(self, w: list[str], path: Path, n: int, depth: int, where: Where) -> None:
        # if COND then CMD... [elif COND CMD...]... [else CMD...]
        if len(w) < 3 or w[2] != "then":
            raise where.error(
                f"expected 'if \"condition\" then \"command\" ...', found '{' '.join(w[:4])}'"
            )
        # (condition, commands) of each arm; condition None: the else arm
        arms: list[tuple[str | None, list[str]]] = [(w[1], [])]
        k = 3
        while k < len(w):
            if w[k] == "elif" and k + 1 < len(w):
                arms.append((w[k + 1], []))
                k += 2
            elif w[k] == "else":
                arms.append((None, []))
                k += 1
            else:
                arms[-1][1].append(w[k])
                k += 1
        chosen = None
        for cond, cmds in arms:
            if cond is None:
                chosen = cmds
                break
            try:
                v = self._eval(self.substitute(cond, strict=True))
            except (_Unknown, ValueError, TypeError):
                break  # undecidable: every branch is a candidate
            if isinstance(v, float) and v != 0:
                chosen = cmds
                break
        else:
            chosen = []  # every condition false and no else
        if chosen is not None:
            for c in chosen:
                self.command(c, path, n, depth)
            return
        self.candidates(arms, path, n, depth)

    def candidates(self, arms, path: Path, n: int, depth: int) -> None:
        info = self.info
        before = dict(info.computes)
        seen: dict[str, set] = {}
        for _cond, cmds in arms:
            info.computes = dict(before)
            for c in cmds:
                self.command(c, path, n, depth)
            for cid, d in info.computes.items():
                if before.get(cid) != d:
                    seen.setdefault(cid, set()).add((d[0], tuple(d[1])))
        info.computes = before
        for cid, defs in seen.items():
            if len(defs) == 1:
                style, kws = next(iter(defs))
                info.computes[cid] = (style, list(kws))
            else:
                info.computes.pop(cid, None)
                alts = " / ".join(f"'{s} {' '.join(k)}'" for s, k in sorted(defs))
                info.ambiguous[cid] = f"the if at {path.name} line {n}: {alts}"


def _matching(line: str, open_at: int) -> int:
    level = 0
    for k in range(open_at, len(line)):
        if line[k] == "(":
            level += 1
        elif line[k] == ")":
            level -= 1
            if level == 0:
                return k
    return -1


def _read_text(path) -> str:
    with open_binary(str(path)) as f:
        return f.read().decode("utf-8", "replace")


def parse_script(path) -> ScriptInfo:
    """Read an input script or a log file and collect compute, pair_style and 2-D facts.

    Parameters
    ----------
    path : str or path-like
        ``in.*`` input script or ``log.lammps`` (either engine), possibly gzip.

    Returns
    -------
    ScriptInfo

    Raises
    ------
    DumpParseError
        A line that no engine would run (an unterminated quote, an ``if``
        without ``then``, includes nested past 16 levels), with file and line.
    """
    text = _read_text(path)
    info = ScriptInfo(path=str(Path(path)))
    first = text.lstrip()[:40]
    for name in ("LAMMPS", "LIGGGHTS"):
        if first.startswith(name + " ("):
            info.is_log, info.banner = True, name
    _Runner(info).run(text, Path(path), 0)
    return info


def script_engine(info: ScriptInfo) -> str | None:
    """``"liggghts"`` or ``"lammps"`` when the script or log tells, else None."""
    styles = {s for s, _k in info.computes.values()}
    if info.banner == "LIGGGHTS" or styles & {"pair/gran/local", "wall/gran/local"}:
        return "liggghts"
    if info.banner == "LAMMPS" or styles & {"pair/local", "property/local"}:
        return "lammps"
    return None
