r"""Run files: one CSV format for joint trajectories, measured or simulated.

The same reader serves the references of :mod:`krondyn.sim.control` (``krondyn simulate
--reference``), the runs of identification (``krondyn identify --data``) and the excitation
trajectories of ``krondyn excite``; ``krondyn simulate`` writes it. See ``docs/run-files.md``.

::

    # krondyn run
    # robot: puma560
    # joints: link1, link2, link3, link4, link5, link6
    t,q1,...,q6,qd1,...,qd6,qdd1,...,qdd6,tau1,...,tau6
    0,0.1,...

* Comment lines start with ``#``; before the column line, ``# key: value`` lines give the
  ``robot`` (its name), the ``joints`` (the names of the links they move, comma-separated)
  and, optionally, the ``bandwidth`` of the trajectory in Hz; other comments are skipped.
  Blank lines are skipped.
* The first other line names the columns, in any order: ``t`` and ``q1..qn`` are required;
  the blocks ``qd1..qdn``, ``qdd1..qddn`` and ``tau1..taun`` are each present in full or
  not at all. ``q_r1..q_rn``, ``e1..en`` and ``energy`` (written by ``krondyn simulate``)
  are read and ignored. Any other column is an error unless *columns* maps it to one of
  these names or to ``-`` (ignore).
* One sample per line, plain decimal numbers only (no expressions, no nan or inf), times
  strictly increasing. At most :data:`MAX_ROWS` samples and :data:`MAX_COLUMNS` columns.

Every error is one line naming the file, the line and the column
(:class:`RunFileError`).

>>> import numpy as np, tempfile, os
>>> run = Run(t=np.array([0.0, 0.1]), q=np.array([[0.0], [0.5]]), robot="one", joints=("arm",))
>>> path = os.path.join(tempfile.mkdtemp(), "r.csv")
>>> write_run(path, run)
>>> back = read_run(path, n=1)
>>> back.q[:, 0].tolist(), back.robot, back.joints, back.qd is None
([0.0, 0.5], 'one', ('arm',), True)
"""
from __future__ import annotations

import math
import os
import re
from array import array
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import KrondynError, RunFileError
from .files import write_atomic
from .numbers import NUMBER_RE

__all__ = ["Run", "RunFileError", "read_run", "write_run", "parse_column_map", "MAX_ROWS", "MAX_COLUMNS",
           "MAX_BYTES", "MAX_LINE_BYTES", "MAX_VALUES", "BLOCKS"]

#: The most samples a run file may hold (a 1 kHz log of 16 minutes).
MAX_ROWS = 1_000_000
#: The most columns a run file may hold.
MAX_COLUMNS = 1024
#: The most bytes a run file may hold (a 1 kHz log of 16 minutes with 30 columns: about 500 MB).
MAX_BYTES = 1 << 30
#: The most bytes one line may hold (1024 columns of 64 characters).
MAX_LINE_BYTES = 1 << 16
#: The most numbers a run may hold in all (samples × columns read; 400 MB of doubles).
MAX_VALUES = 50_000_000
#: The optional blocks of columns, in the order they are written.
BLOCKS = ("qd", "qdd", "tau")
#: Columns ``krondyn simulate`` writes beside the run (read and ignored).
_INFO = re.compile(r"^(q_r[1-9]\d*|e[1-9]\d*|energy)$")
_COLUMN = re.compile(r"^(t|(q|qd|qdd|tau)([1-9]\d*))$")
_NUMBER = NUMBER_RE          # ASCII digits only (io/numbers.py)
_META = re.compile(r"^#\s*([A-Za-z_]+)\s*:\s*(.*)$")


@dataclass(frozen=True)
class Run:
    """Samples of one run: t (N,), q (N, n) and, where known, qd, qdd, tau (N, n).

    Attributes
    ----------
    robot : str or None
        The robot the run was recorded on (the ``# robot:`` line).
    joints : tuple of str or None
        The names of the links the joints move (the ``# joints:`` line).
    bandwidth : float or None
        The highest frequency of the trajectory in Hz, where the file says (``# bandwidth:``).
    """
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    tau: np.ndarray | None = None
    source: str = "<run>"
    robot: str | None = None
    joints: tuple[str, ...] | None = None
    bandwidth: float | None = None
    extra: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def n(self) -> int:
        return self.q.shape[1]

    @property
    def samples(self) -> int:
        return self.q.shape[0]

    def with_(self, **changes) -> "Run":
        """A copy with some fields replaced."""
        return replace(self, **changes)


def _header_names(n: int, blocks) -> list[str]:
    names = ["t"] + [f"q{i}" for i in range(1, n + 1)]
    for b in blocks:
        names += [f"{b}{i}" for i in range(1, n + 1)]
    return names


def parse_column_map(text: str | None, option: str = "--columns") -> dict[str, str]:
    """``"time=t,pos1=q1,current=-"`` → ``{"time": "t", "pos1": "q1", "current": "-"}``.

    >>> parse_column_map("time=t, current=-")
    {'time': 't', 'current': '-'}
    """
    if not text:
        return {}
    out = {}
    for item in text.split(","):
        name, sep, target = (s.strip() for s in item.partition("="))
        if not sep or not name or not target:
            raise RunFileError(f"{option}: expected FILE_COLUMN=NAME pairs, got {item.strip()!r}")
        if target != "-" and not _COLUMN.match(target):
            raise RunFileError(f"{option}: {name}={target}: NAME must be t, q<i>, qd<i>, qdd<i>, tau<i> or -")
        if name in out:
            raise RunFileError(f"{option}: {name!r} is mapped twice")
        out[name] = target
    return out


def read_run(path, robot=None, *, n: int | None = None, require=(), columns=None,
             max_rows: int = MAX_ROWS) -> Run:
    """Read a run file (format: the module docstring).

    Parameters
    ----------
    path : path-like
    robot : Robot, optional
        The robot the run is for: the number of q columns must be its n, and the ``# robot:``
        and ``# joints:`` lines, where present, must name it and its links.
    n : int, optional, keyword-only
        The number of joints, without a robot.
    require : iterable of {"qd", "qdd", "tau"}, keyword-only
        Blocks that must be present.
    columns : mapping, optional, keyword-only
        File column → run column (``t``, ``q3``, ...) or ``"-"`` to ignore it.
    max_rows : int, keyword-only
        At most this many samples (default :data:`MAX_ROWS`).

    Returns
    -------
    Run

    Raises
    ------
    RunFileError
        One line naming the file, line and column of the first problem.
    """
    name = os.fspath(path)
    columns = dict(columns or {})
    if robot is not None:
        n = robot.n
    try:
        fh = open(name, "rb")
    except OSError as exc:
        raise RunFileError(f"{name}: cannot read: {exc.strerror or exc}") from None
    meta: dict[str, tuple[str, int]] = {}
    header, header_line, rows = None, 0, 0
    values = array("d")                       # the samples, flat: 8 bytes a number
    previous = -math.inf
    take: list[int] = []
    try:
        with fh:
            for lineno, line in enumerate(_lines(fh, name), 1):
                text = line.strip()
                if not text:
                    continue
                if text.startswith("#"):
                    m = _META.match(text)
                    if header is None and m:
                        meta[m.group(1).lower()] = (m.group(2).strip(), lineno)
                    continue
                cells = [c.strip() for c in text.split(",")]
                if header is None:
                    header, header_line = cells, lineno
                    take = _check_header(name, lineno, header, columns, n, robot)
                    continue
                if len(cells) != len(header):
                    raise RunFileError(f"{name}: line {lineno}: expected {len(header)} values "
                                       f"(the header's columns), got {len(cells)}")
                if rows >= max_rows:
                    raise RunFileError(f"{name}: line {lineno}: more than {max_rows} samples "
                                       "(split the run or decimate it)")
                if (rows + 1) * len(take) > MAX_VALUES:
                    raise RunFileError(f"{name}: line {lineno}: more than {MAX_VALUES} numbers in all "
                                       "(split the run or decimate it)")
                row = []
                for col in take:
                    cell = cells[col]
                    if not _NUMBER.fullmatch(cell):
                        raise RunFileError(f"{name}: line {lineno}, column {col + 1} ({header[col]}): "
                                           f"{cell[:40]!r} is not a number")
                    value = float(cell)
                    if not math.isfinite(value):
                        raise RunFileError(f"{name}: line {lineno}, column {col + 1} ({header[col]}): "
                                           f"{cell[:40]!r} is out of range")
                    row.append(value)
                if rows and row[0] <= previous:
                    raise RunFileError(f"{name}: line {lineno}, column {take[0] + 1} ({header[take[0]]}): "
                                       f"time {row[0]:g} does not increase (previous {previous:g})")
                values.extend(row)
                rows += 1
                previous = row[0]
    except UnicodeDecodeError:
        raise RunFileError(f"{name}: not a UTF-8 text file") from None
    except OSError as exc:
        raise RunFileError(f"{name}: cannot read: {exc.strerror or exc}") from None
    if header is None:
        raise RunFileError(f"{name}: no header line (expected t,q1,...,qn[,qd1..][,qdd1..][,tau1..])")
    if rows < 2:
        raise RunFileError(f"{name}: line {header_line}: need at least two samples after the header")
    mapped = [columns.get(header[c], header[c]) for c in take]
    nq = sum(1 for h in mapped if re.fullmatch(r"q\d+", h))
    blocks = [b for b in BLOCKS if f"{b}1" in mapped]
    missing = [b for b in require if b not in blocks]
    if missing:
        want = ", ".join(f"{b}1..{b}{nq}" for b in missing)
        raise RunFileError(f"{name}: line {header_line}: the header lacks the column(s) {want}")
    a = np.frombuffer(values, dtype=float).reshape(rows, len(take)).copy()
    index = {h: k for k, h in enumerate(mapped)}

    def block(prefix):
        return a[:, [index[f"{prefix}{i}"] for i in range(1, nq + 1)]]

    joints = None
    if "joints" in meta:
        joints = tuple(s.strip() for s in meta["joints"][0].split(",") if s.strip())
        if len(joints) != nq:
            raise RunFileError(f"{name}: line {meta['joints'][1]}: the joints line names {len(joints)} joints, "
                               f"the header has {nq} q columns")
    bandwidth = None
    if "bandwidth" in meta:
        text, lineno = meta["bandwidth"]
        value = text.split()[0] if text.split() else ""
        if not _NUMBER.fullmatch(value) or not (math.isfinite(float(value)) and float(value) > 0):
            raise RunFileError(f"{name}: line {lineno}: bandwidth: expected a positive number of Hz, got {text!r}")
        bandwidth = float(value)
    run = Run(t=a[:, index["t"]], q=block("q"), **{b: block(b) for b in blocks}, source=name,
              robot=meta["robot"][0] if "robot" in meta else None, joints=joints, bandwidth=bandwidth)
    if robot is not None:
        check_run(run, robot, lines=meta)
    return run


def _lines(fh, name):
    """The lines of the binary file *fh* as text, each at most MAX_LINE_BYTES, MAX_BYTES in all."""
    total = 0
    lineno = 0
    while True:
        raw = fh.readline(MAX_LINE_BYTES + 1)
        if not raw:
            return
        lineno += 1
        total += len(raw)
        if total > MAX_BYTES:
            raise RunFileError(f"{name}: line {lineno}: the file is larger than {MAX_BYTES} bytes "
                               "(split the run or decimate it)")
        if len(raw) > MAX_LINE_BYTES:
            raise RunFileError(f"{name}: line {lineno}: longer than {MAX_LINE_BYTES} bytes (not a run file?)")
        if b"\0" in raw:
            raise RunFileError(f"{name}: line {lineno}: a NUL byte: not a text file")
        try:
            yield raw.decode("utf-8-sig" if lineno == 1 else "utf-8")
        except UnicodeDecodeError:
            raise RunFileError(f"{name}: line {lineno}: not UTF-8 text") from None


def _check_header(name, lineno, header, columns, n, robot=None):
    """Validate the column line; return the indices of the columns to read (t first)."""
    if len(header) > MAX_COLUMNS:
        raise RunFileError(f"{name}: line {lineno}: more than {MAX_COLUMNS} columns")
    for key in columns:
        if key not in header:
            raise RunFileError(f"{name}: line {lineno}: --columns maps {key!r}, which is not a column of the file")
    seen: dict[str, int] = {}
    take = []
    for col, raw in enumerate(header, 1):
        if raw in header[:col - 1]:
            raise RunFileError(f"{name}: line {lineno}, column {col}: column {raw!r} appears twice")
        target = columns.get(raw, raw)
        if target == "-" or (raw not in columns and _INFO.match(raw)):
            continue
        if not _COLUMN.match(target):
            raise RunFileError(f"{name}: line {lineno}, column {col}: unknown column {raw!r} (expected t, q<i>, "
                               "qd<i>, qdd<i>, tau<i>; map or ignore others with --columns NAME=q1,NAME=-)")
        if target in seen:
            raise RunFileError(f"{name}: line {lineno}, column {col}: {raw!r} gives {target}, as column "
                               f"{seen[target]} does")
        seen[target] = col
        take.append(col - 1)
    if "t" not in seen:
        raise RunFileError(f"{name}: line {lineno}: the header has no column t (the time in s)")
    take.sort(key=lambda c: columns.get(header[c], header[c]) != "t")      # t first
    nq = sum(1 for h in seen if re.fullmatch(r"q\d+", h))
    if nq == 0:
        raise RunFileError(f"{name}: line {lineno}: the header names no q1..qn columns")
    if n is not None and nq != n:
        who = (f"robot {robot.name} has {n} ({', '.join(link.name for link in robot.coordinate_links)})" if robot is not None
               else f"the robot has {n}")
        raise RunFileError(f"{name}: line {lineno}: {nq} joints in the run (q1..q{nq}), {who}")
    for prefix in ("q",) + BLOCKS:
        have = {int(h[len(prefix):]) for h in seen if re.fullmatch(rf"{prefix}\d+", h)}
        if have and have != set(range(1, nq + 1)):
            lack = sorted(set(range(1, nq + 1)) - have)
            more = sorted(have - set(range(1, nq + 1)))
            what = (f"lacks {', '.join(f'{prefix}{i}' for i in lack)}" if lack
                    else f"has {', '.join(f'{prefix}{i}' for i in more)} beyond q{nq}")
            raise RunFileError(f"{name}: line {lineno}: the {prefix} columns do not match q1..q{nq}: the header {what}")
    return take


def check_run(run: Run, robot, *, lines=None) -> None:
    """Raise :class:`RunFileError` if *run* was not recorded on *robot* (joint count, robot and joint names)."""
    lines = lines or {}
    names = tuple(link.name for link in robot.coordinate_links)
    if run.n != robot.n:
        raise RunFileError(f"{run.source}: {run.n} joints in the run, robot {robot.name} has {robot.n} "
                           f"({', '.join(names)})")
    where = f"line {lines['robot'][1]}: " if "robot" in lines else ""
    if run.robot is not None and run.robot != robot.name:
        raise RunFileError(f"{run.source}: {where}recorded on robot {run.robot!r}, not {robot.name!r} "
                           "(edit the '# robot:' line if it is the same arm)")
    if run.joints is not None and run.joints != names:
        where = f"line {lines['joints'][1]}: " if "joints" in lines else ""
        raise RunFileError(f"{run.source}: {where}the run's joints ({', '.join(run.joints)}) are not robot "
                           f"{robot.name}'s ({', '.join(names)})")


def write_run(path, run: Run, *, extra=None, comments=()) -> None:
    """Write *run* in the run format (full double precision), atomically.

    Parameters
    ----------
    extra : mapping of str to ndarray, optional, keyword-only
        Informational columns written after the run's (e.g. ``q_r1``, ``energy``), shape (N,) each.
    comments : iterable of str, keyword-only
        Further ``# ...`` lines after the robot and joints lines.
    """
    n = run.n
    blocks = [b for b in BLOCKS if getattr(run, b) is not None]
    names = _header_names(n, blocks)
    parts = [run.t[:, None], run.q] + [getattr(run, b) for b in blocks]
    extra = dict(extra or {})
    names += list(extra)
    parts += [np.asarray(v, dtype=float).reshape(-1, 1) for v in extra.values()]
    data = np.hstack(parts) if run.samples else np.empty((0, len(names)))
    lines = ["# krondyn run"]
    if run.robot is not None:
        lines.append(f"# robot: {_one(run.robot)}")
    if run.joints is not None:
        lines.append(f"# joints: {', '.join(_one(j) for j in run.joints)}")
    if run.bandwidth is not None:
        lines.append(f"# bandwidth: {run.bandwidth!r} Hz")
    lines += ["# " + "".join(ch if ch.isprintable() else " " for ch in str(c)) for c in comments]
    lines.append(",".join(names))
    lines += [",".join(repr(float(x)) for x in row) for row in data]
    write_atomic(path, "\n".join(lines) + "\n")


def _one(text: str) -> str:
    """A name fit for a header line: one line, no commas."""
    return "".join(ch if ch.isprintable() and ch != "," else "_" for ch in str(text))


def run_for(robot, t, q, qd=None, qdd=None, tau=None, *, bandwidth=None) -> Run:
    """A :class:`Run` of *robot* (its name and link names in the header)."""
    arr = [None if x is None else np.asarray(x, dtype=float) for x in (q, qd, qdd, tau)]
    return Run(t=np.asarray(t, dtype=float), q=arr[0], qd=arr[1], qdd=arr[2], tau=arr[3], robot=robot.name,
               joints=tuple(link.name for link in robot.coordinate_links), bandwidth=bandwidth)
