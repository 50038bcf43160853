r"""What the 3-D viewer shows, as numbers: triangle meshes rigidly attached to the link frames.

A :class:`Scene` is a robot's chain (:class:`~krondyn.chain.ChainNumbers`) and a tuple of
:class:`Shape` objects. Each shape hangs off one *body*: 0 is the base (frame 0, fixed), i = 1..n
is link frame i, which moves with q as :math:`T_{0,i}(q)` (paper eq. 15, by
:func:`krondyn.chain.link_transforms`). A shape's pose in the base frame at q is
:math:`T_{0,\mathrm{body}}(q)\,X`, with X fixed; its vertices are given in that frame.

Where the shapes come from (:func:`build_scene`):

* **a URDF with visuals**: every ``<visual>`` of every URDF link
  (:func:`krondyn.io.visuals.read_visuals`). The dynamics reader merges fixed joints (and
  joints off the chain, held at zero) into the moving link above them; here each URDF link
  keeps its own frame: X is the composition of the fixed joint origins from the body's link
  down to it, then the visual's origin. Links above the first moving joint hang off the base
  (the chain's first link frame is found among them by its origin). Boxes, cylinders and
  spheres are meshed here; STL and COLLADA (DAE) meshes are read by ``trimesh``, after their
  path has been resolved inside the robot's package directories (:func:`resolve_mesh_path`) and
  the file checked against :data:`MAX_MESH_BYTES`; a DAE's XML is checked by ``defusedxml``
  first and its external references (textures) are never read. A mesh that cannot be found
  or read is drawn as a sphere at its origin plus the body's link geometry, with a
  :class:`MeshWarning`.
* **any other robot** (robot files, DH, URDFs without visuals): link geometry — a cylinder
  from each frame origin to the next joint (a prismatic joint: where it sits at q = 0; the gap
  is its travel), a cylinder from the joint to its link frame, and
  at each joint a short cylinder along a revolute joint's axis or a box along a prismatic one.

>>> import krondyn
>>> scene = build_scene(krondyn.load("planar2r"))
>>> scene.origin, len(scene.shapes), scene.chain.n     # per link: joint → frame cylinder, joint marker
('link geometry', 4, 2)
>>> T = scene.body_transforms([0.0, 0.0])
>>> T.shape, T[2, :3, 3].round(6).tolist()            # link frame 2 at q = 0: (l1 + l2, 0, 0)
((3, 4, 4), [1.8, 0.0, 0.0])
"""
from __future__ import annotations

import io
import math
import os
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..chain import ChainNumbers, chain_numbers, link_transforms
from ..errors import KrondynError, MeshPathError, MeshWarning, StateError
from .draw import tool_transform

__all__ = ["Shape", "Scene", "MeshWarning", "MeshPathError", "build_scene", "resolve_mesh_path", "load_mesh",
           "package_root", "urdf_bodies", "link_geometry", "MAX_MESH_BYTES", "MAX_TRIANGLES", "MAX_SCENE_BYTES",
           "MESH_SUFFIXES"]

#: largest mesh file read (bytes)
MAX_MESH_BYTES = 32_000_000
#: at most this many triangles in one scene; meshes past the budget are drawn as primitives
MAX_TRIANGLES = 4_000_000
#: at most this many bytes of mesh files read for one scene (each file once)
MAX_SCENE_BYTES = 256_000_000
#: the largest |q| shown (rad or m), and the largest coordinate of a mesh vertex (m)
MAX_Q = 1e6
MAX_COORDINATE = 1e6
#: the mesh formats read
MESH_SUFFIXES = (".stl", ".dae")
#: how far above a URDF file a ``package.xml`` is looked for
_PACKAGE_LEVELS = 8
_LINK_RGBA = (0.15, 0.38, 0.8, 1.0)
_JOINT_RGBA = (0.93, 0.55, 0.18, 1.0)
_MISSING_RGBA = (0.85, 0.25, 0.25, 1.0)


def _frozen(a, dtype=float) -> np.ndarray:
    a = np.array(a, dtype=dtype)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Shape:
    """A triangle mesh rigidly attached to one body of the chain (read-only arrays).

    Attributes
    ----------
    name : str
        A scene name: ``"<link>/visual<k>"`` (and ``"/part<j>"`` for a mesh file of several parts),
        ``"link<i>/segment<k>"``, ``"joint<i>"``.
    body : int
        0 for the base (frame 0), i for link frame i (1..n).
    X : (4, 4)
        The shape's frame in the body frame.
    vertices : (V, 3)
        In the shape's frame (a mesh's scale applied).
    faces : (F, 3) int
    rgba : tuple of 4 float
    kind : {"mesh", "box", "cylinder", "sphere"}
    link : str
        The URDF link (or krondyn link) it belongs to.
    """
    name: str
    body: int
    X: np.ndarray
    vertices: np.ndarray
    faces: np.ndarray
    rgba: tuple[float, float, float, float]
    kind: str
    link: str


@dataclass(frozen=True, eq=False)
class Scene:
    """A robot's shapes and chain: everything the viewer draws (module docstring).

    Attributes
    ----------
    name : str
    chain : ChainNumbers
    tool : (4, 4) or None
        T_n_tool, the tool frame in link frame n.
    shapes : tuple of Shape
    origin : {"urdf visuals", "link geometry"}
    length : float
        A length for triads and markers: a tenth of the chain's reach.
    warnings : tuple of str
        What could not be drawn as the file says (missing meshes), one line each.
    """
    name: str
    chain: ChainNumbers
    tool: np.ndarray | None
    shapes: tuple[Shape, ...]
    origin: str
    length: float
    warnings: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return self.chain.n

    def check_q(self, q) -> np.ndarray:
        """q as a float array of shape (n,); :class:`StateError` otherwise."""
        try:
            q = np.asarray(q, dtype=float)
        except (TypeError, ValueError):
            raise StateError("q: not an array of numbers") from None
        if q.shape != (self.n,):
            raise StateError(f"q: expected shape ({self.n},), got {q.shape}")
        if not np.all(np.isfinite(q)):
            raise StateError("q: contains non-finite values")
        if not np.all(np.abs(q) <= MAX_Q):
            raise StateError(f"q: values must lie within ±{MAX_Q:g} (rad or m)")
        return q

    def body_transforms(self, q) -> np.ndarray:
        """(n + 1, 4, 4): the base (identity) and the link frames T_0_i at q (eq. 15)."""
        q = self.check_q(q)
        return np.array([np.eye(4), *link_transforms(self.chain, q)])

    def shape_transforms(self, q) -> np.ndarray:
        """(S, 4, 4): every shape's frame in the base frame at q, :math:`T_{0,\\mathrm{body}}\\,X`."""
        T = self.body_transforms(q)
        return np.array([T[s.body] @ s.X for s in self.shapes]).reshape(len(self.shapes), 4, 4)

    def triangles(self) -> int:
        return sum(len(s.faces) for s in self.shapes)


# ---------------------------------------------------------------------------
# primitive meshes (vertices in the shape frame)

def box_mesh(size) -> tuple[np.ndarray, np.ndarray]:
    """A box of edge lengths *size* (x, y, z), centred: 8 vertices, 12 triangles."""
    sx, sy, sz = (float(s) / 2 for s in size)
    v = np.array([[x, y, z] for x in (-sx, sx) for y in (-sy, sy) for z in (-sz, sz)])
    f = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])
    return v, f


def cylinder_mesh(radius: float, length: float, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """A closed cylinder along z, centred (URDF's ``<cylinder>``)."""
    a = np.linspace(0, 2 * np.pi, segments, endpoint=False)
    ring = np.stack([radius * np.cos(a), radius * np.sin(a)], axis=1)
    h = length / 2
    v = np.vstack([np.c_[ring, np.full(segments, -h)], np.c_[ring, np.full(segments, h)], [[0, 0, -h], [0, 0, h]]])
    faces = []
    for k in range(segments):
        j = (k + 1) % segments
        faces += [[k, j, segments + j], [k, segments + j, segments + k],
                  [2 * segments, j, k], [2 * segments + 1, segments + k, segments + j]]
    return v, np.array(faces)


def sphere_mesh(radius: float, rings: int = 10, segments: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """A UV sphere about the origin."""
    v = [[0, 0, radius]]
    for r in range(1, rings):
        th = np.pi * r / rings
        for s in range(segments):
            ph = 2 * np.pi * s / segments
            v.append([radius * math.sin(th) * math.cos(ph), radius * math.sin(th) * math.sin(ph), radius * math.cos(th)])
    v.append([0, 0, -radius])
    f = []
    idx = lambda r, s: 1 + (r - 1) * segments + s % segments   # noqa: E731
    for s in range(segments):
        f.append([0, idx(1, s), idx(1, s + 1)])
        f.append([len(v) - 1, idx(rings - 1, s + 1), idx(rings - 1, s)])
    for r in range(1, rings - 1):
        for s in range(segments):
            f += [[idx(r, s), idx(r + 1, s), idx(r + 1, s + 1)], [idx(r, s), idx(r + 1, s + 1), idx(r, s + 1)]]
    return np.array(v, dtype=float), np.array(f)


def _segment(p0, p1, radius: float) -> tuple[np.ndarray, np.ndarray] | None:
    """A cylinder from p0 to p1 (None if they coincide): its frame X and the mesh's vertices and faces."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    length = float(np.linalg.norm(d))
    if length < 1e-9:
        return None
    return _along(d / length, (p0 + p1) / 2), cylinder_mesh(radius, length)


def _along(z, centre) -> np.ndarray:
    """A frame at *centre* whose z axis is the unit vector *z*."""
    z = np.asarray(z, float)
    helper = np.array([1.0, 0, 0]) if abs(z[0]) < 0.9 else np.array([0, 1.0, 0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    X = np.eye(4)
    X[:3, :3] = np.c_[x, np.cross(z, x), z]
    X[:3, 3] = centre
    return X


def _scale(chain: ChainNumbers) -> float:
    reach = sum(float(np.linalg.norm(l.origin[:3, 3]) + np.linalg.norm(l.tip[:3, 3])) for l in chain.links)
    return 0.1 * reach if reach > 0 else 0.1


def link_geometry(chain: ChainNumbers, length: float, bodies=None) -> list[Shape]:
    """Cylinders between the joint frames and joint markers (module docstring), for *bodies*
    (default all, 0..n)."""
    shapes: list[Shape] = []
    radius = 0.25 * length
    wanted = set(range(chain.n + 1)) if bodies is None else set(bodies)
    for i, link in enumerate(chain.links, start=1):
        # body i-1: its frame origin → joint i (at origin_i in frame i-1)
        if i - 1 in wanted:
            seg = _segment(np.zeros(3), link.origin[:3, 3], radius)
            if seg is not None:
                X, (v, f) = seg
                shapes.append(Shape(f"link{i - 1}/segment{i}", i - 1, _frozen(X), _frozen(v), _frozen(f, int),
                                    _LINK_RGBA, "cylinder", chain.links[i - 2].name if i > 1 else "base"))
        if i not in wanted:
            continue
        # body i: the joint (at tip_i⁻¹ in frame i) → frame i's origin, and the joint's marker
        J = np.linalg.inv(link.tip)
        seg = _segment(J[:3, 3], np.zeros(3), radius)
        if seg is not None:
            X, (v, f) = seg
            shapes.append(Shape(f"link{i}/segment0", i, _frozen(X), _frozen(v), _frozen(f, int), _LINK_RGBA,
                                "cylinder", link.name))
        axis = J[:3, :3] @ link.axis
        X = _along(axis, J[:3, 3])
        if link.kind == "revolute":
            v, f = cylinder_mesh(1.6 * radius, 5 * radius)
            kind = "cylinder"
        else:
            v, f = box_mesh((2.4 * radius, 2.4 * radius, 5 * radius))
            kind = "box"
        shapes.append(Shape(f"joint{i}", i, _frozen(X), _frozen(v), _frozen(f, int), _JOINT_RGBA, kind, link.name))
    return shapes


# ---------------------------------------------------------------------------
# mesh files: where they are, and reading them

def _inside(path: Path, root: Path) -> bool:
    try:
        path.relative_to(root)
        return True
    except ValueError:
        return False


def package_root(urdf_path) -> Path:
    """The directory a URDF's relative mesh paths must stay in: the nearest directory above the
    file (at most 8 levels) holding a ``package.xml``; else the file's directory, or its parent
    when that directory is called ``urdf`` (the ROS layout ``PKG/urdf/robot.urdf``, ``PKG/meshes``)."""
    here = Path(urdf_path).resolve().parent
    for d in [here, *here.parents][:_PACKAGE_LEVELS]:
        if (d / "package.xml").is_file():
            return d
    return here.parent if here.name == "urdf" else here


def resolve_mesh_path(filename: str, urdf_path, package_dirs=()) -> Path:
    """The file a URDF mesh *filename* names, inside the robot's package directories.

    Parameters
    ----------
    filename : str
        ``package://PKG/path``, ``file:///abs/path``, an absolute path, or a path relative to
        the URDF file's directory.
    urdf_path : path-like
        The URDF file.
    package_dirs : iterable of path-like
        Directories that are packages (their name is PKG) or that hold packages
        (``DIR/PKG``), searched first for ``package://PKG``.

    Returns
    -------
    Path
        The resolved (symlink-free) path of an existing regular file.

    Raises
    ------
    MeshPathError
        A name that leaves its package directory (``..``, a symlink out, an absolute path
        elsewhere), an unknown package, or no such file. Allowed directories: for
        ``package://PKG``, the package PKG — a directory among *package_dirs* (or below
        one) or above the URDF file named PKG; for other names, :func:`package_root` of the
        URDF and the *package_dirs*.
    """
    if "\x00" in filename:
        raise MeshPathError(f"{filename!r}: a NUL character in the path")
    urdf_dir = Path(urdf_path).resolve().parent
    dirs = [Path(d).resolve() for d in package_dirs]
    if filename.startswith("package://"):
        pkg, _, rest = filename[len("package://"):].partition("/")
        if not pkg or not rest or pkg in (".", ".."):
            raise MeshPathError(f"{filename}: expected package://PACKAGE/PATH")
        roots = [d for d in dirs if d.name == pkg] + [(d / pkg).resolve() for d in dirs if (d / pkg).is_dir()]
        roots += [d for d in [urdf_dir, *urdf_dir.parents] if d.name == pkg]
        if not roots:
            raise MeshPathError(f"{filename}: no package '{pkg}' (not a directory above the URDF file "
                                "nor given with --package-dir)")
        candidates = [(root, root / rest) for root in roots]
    else:
        rest = filename[len("file://"):] if filename.startswith("file://") else filename
        path = Path(rest)
        roots = [package_root(urdf_path), *dirs]
        candidates = [(root, path if path.is_absolute() else urdf_dir / path) for root in roots]
    for root, path in candidates:
        real = Path(os.path.realpath(path))
        if not _inside(real, root):
            continue
        if real.is_file():
            return real
    root, path = candidates[0]
    if not any(_inside(Path(os.path.realpath(p)), r) for r, p in candidates):
        raise MeshPathError(f"{filename}: outside the robot's package directories ({root})")
    raise MeshPathError(f"{filename}: no such file")


def load_mesh(path, *, max_bytes: int = MAX_MESH_BYTES) -> list[tuple[np.ndarray, np.ndarray, tuple | None]]:
    """The triangle meshes of an STL or COLLADA file: (vertices (V, 3), faces (F, 3), rgba or None)
    per part, in the file's units, with the file's own node transforms applied.

    Raises
    ------
    MeshPathError
        An unknown suffix, a file larger than *max_bytes*, unsafe or malformed content.
    KrondynError
        ``trimesh`` (the ``view`` extra) is not installed.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshPathError(f"{path}: unknown mesh format {suffix or '(none)'!r} (read: {', '.join(MESH_SUFFIXES)})")
    try:
        import trimesh
    except ImportError:
        raise KrondynError("trimesh is needed to read mesh files; install with pip install 'krondyn[view]'") from None
    try:
        if path.stat().st_size > max_bytes:
            raise MeshPathError(f"{path}: larger than {max_bytes} bytes (see docs/security.md)")
        with open(path, "rb") as fh:
            raw = fh.read(max_bytes + 1)
    except OSError as exc:
        raise MeshPathError(f"{path}: cannot read: {exc.strerror or exc}") from None
    if len(raw) > max_bytes:
        raise MeshPathError(f"{path}: larger than {max_bytes} bytes (see docs/security.md)")
    if suffix == ".dae":
        import defusedxml
        import defusedxml.ElementTree as DET
        try:
            DET.fromstring(raw, forbid_dtd=True, forbid_entities=True, forbid_external=True)
        except (defusedxml.DefusedXmlException, DET.ParseError, ValueError, LookupError) as exc:
            raise MeshPathError(f"{path}: not a safe, well-formed COLLADA file ({type(exc).__name__})") from None
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            loaded = trimesh.load(io.BytesIO(raw), file_type=suffix[1:], force="scene", resolver=None)
        parts = loaded.dump() if hasattr(loaded, "dump") else [loaded]
    except Exception as exc:      # trimesh and pycollada raise many kinds on malformed files
        raise MeshPathError(f"{path}: cannot read the mesh ({type(exc).__name__})") from None
    out = []
    for part in parts:
        v = np.asarray(getattr(part, "vertices", ()), dtype=float)
        f = np.asarray(getattr(part, "faces", ()), dtype=np.int64)
        if v.ndim != 2 or v.shape[1:] != (3,) or f.ndim != 2 or f.shape[1:] != (3,) or not len(f):
            continue
        if not np.all(np.isfinite(v)) or f.min() < 0 or f.max() >= len(v):
            raise MeshPathError(f"{path}: malformed mesh data (non-finite vertices or bad faces)")
        out.append((v, f, _mesh_rgba(part)))
    if not out:
        raise MeshPathError(f"{path}: no triangles")
    return out


def _mesh_rgba(part) -> tuple | None:
    visual = getattr(part, "visual", None)
    try:
        material = getattr(visual, "material", None)
        color = getattr(material, "main_color", None) if material is not None else None
        if color is None and getattr(visual, "kind", None) in ("face", "vertex"):
            color = np.asarray(visual.face_colors).mean(axis=0)
        if color is None:
            return None
        c = np.asarray(color, dtype=float).ravel()[:4] / 255.0
        return tuple(float(x) for x in c) if c.size == 4 and np.all(np.isfinite(c)) else None
    except Exception:     # a visual without usable colours: the URDF's or the default colour
        return None


# ---------------------------------------------------------------------------
# URDF visuals hung off the chain's bodies

def _rpy(xyz, rpy) -> np.ndarray:
    """The URDF transform of an origin: translation xyz, rotation Rz(yaw) Ry(pitch) Rx(roll)."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    T = np.eye(4)
    T[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    T[:3, 3] = xyz
    return T


def _is_urdf(robot) -> bool:
    source = getattr(robot, "source", "")
    return isinstance(source, str) and source.lower().endswith(".urdf") and os.path.isfile(source)


def urdf_bodies(tree, chain: ChainNumbers) -> dict[str, tuple[int, np.ndarray]]:
    """Every URDF link → (body, X): the body it is rigidly attached to (0 = base, i = link frame i)
    and its frame in that body's frame (fixed joints and joints held at zero composed).

    Raises
    ------
    KrondynError
        If the chain's links are not links of the tree moved by its joints, or the base link
        cannot be found (the robot was not read from this URDF).
    """
    body_of = {link.name: i for i, link in enumerate(chain.links, start=1)}
    for name in body_of:
        j = tree.parent_joint(name)
        if j is None or j.type == "fixed":
            raise KrondynError(f"{tree.source}: link '{name}' of the robot is not moved by a joint of this URDF")
    memo: dict[str, tuple[str, np.ndarray]] = {}

    def walk(start):
        """(the body's link above *start*, or the root; X from it to *start*), memoised: linear overall."""
        if start in body_of:
            return start, np.eye(4)
        path, link = [], start
        while link not in body_of and link not in memo:
            j = tree.parent_joint(link)
            if j is None:
                memo[link] = (link, np.eye(4))
                break
            path.append((link, j))
            link = j.parent
        top, X = (link, np.eye(4)) if link in body_of else memo[link]
        for child, j in reversed(path):
            X = X @ _rpy(j.xyz, j.rpy)
            memo[child] = (top, X)
        return memo[start]

    # the base link: the link above joint 1 from which joint 1's origin is chain.links[0].origin
    first = tree.parent_joint(chain.links[0].name)
    above = [first.parent]
    while tree.parent_joint(above[-1]) is not None:
        above.append(tree.parent_joint(above[-1]).parent)
    top, X_root_parent = walk(first.parent)
    origin = X_root_parent @ _rpy(first.xyz, first.rpy)       # joint 1's frame from the root
    X_root_base = None
    for candidate in above:
        _, X_root_c = walk(candidate)
        if np.allclose(np.linalg.solve(X_root_c, origin), chain.links[0].origin, atol=1e-9):
            X_root_base = X_root_c
            break
    if X_root_base is None:
        raise KrondynError(f"{tree.source}: cannot find the robot's base link in this URDF")
    out = {}
    for name in tree.links:
        top, X = walk(name)
        if top in body_of:
            out[name] = (body_of[top], X)
        else:
            out[name] = (0, np.linalg.solve(X_root_base, X))
    return out


def _urdf_shapes(robot, chain: ChainNumbers, length: float, package_dirs, max_triangles, max_scene_bytes,
                 notes) -> list[Shape] | None:
    from ..io.files import read_limited
    from ..io.urdf import MAX_BYTES, read_urdf_tree
    from ..io.visuals import read_visuals

    raw = read_limited(robot.source, robot.source, "URDF file", MAX_BYTES)
    visuals = read_visuals(raw, source=robot.source)
    if not visuals:
        return None
    tree = read_urdf_tree(raw, source=robot.source)
    bodies = urdf_bodies(tree, chain)
    shapes: list[Shape] = []
    fallback: set[int] = set()
    triangles = bytes_read = 0
    loaded: dict[Path, list] = {}           # a file named by several visuals is read once
    for link, items in visuals.items():
        body, X_link = bodies[link]
        for vis in items:
            X = X_link @ _rpy(vis.xyz, vis.rpy)
            name = f"{link}/visual{vis.index}"
            if vis.kind != "mesh":
                v, f = {"box": lambda s: box_mesh(s), "cylinder": lambda s: cylinder_mesh(*s),
                        "sphere": lambda s: sphere_mesh(*s)}[vis.kind](vis.size)
                shapes.append(Shape(name, body, _frozen(X), _frozen(v), _frozen(f, int), vis.rgba, vis.kind, link))
                triangles += len(f)
                continue
            scale = np.asarray(vis.size, dtype=float)
            try:
                path = resolve_mesh_path(vis.filename, robot.source, package_dirs)
                if path not in loaded:
                    size = path.stat().st_size
                    if bytes_read + size > max_scene_bytes:
                        raise MeshPathError(f"{vis.filename}: the scene's mesh files would exceed {max_scene_bytes} "
                                            "bytes (see docs/security.md)")
                    bytes_read += size
                    loaded[path] = load_mesh(path)
                parts = loaded[path]
                count = sum(len(f) for _, f, _ in parts)
                if triangles + count > max_triangles:
                    raise MeshPathError(f"{vis.filename}: the scene would have more than {max_triangles} "
                                        "triangles (see docs/security.md)")
                if not all(np.all(np.abs(v * scale) <= MAX_COORDINATE) for v, _, _ in parts):
                    raise MeshPathError(f"{vis.filename}: vertices beyond {MAX_COORDINATE:g} m once scaled")
            except MeshPathError as exc:
                message = f"{robot.source}: link '{link}' <visual> {vis.index + 1}: {exc}; drawn as a primitive"
                notes.append(message)
                warnings.warn(message, MeshWarning, stacklevel=3)
                v, f = sphere_mesh(0.5 * length)
                shapes.append(Shape(name, body, _frozen(X), _frozen(v), _frozen(f, int), _MISSING_RGBA,
                                    "sphere", link))
                fallback.add(body)
                continue
            triangles += count
            explicit = vis.rgba
            for k, (v, f, rgba) in enumerate(parts):
                if np.prod(scale) < 0:          # a mirroring scale turns the faces inside out
                    f = f[:, ::-1]
                shapes.append(Shape(name if len(parts) == 1 else f"{name}/part{k}", body, _frozen(X),
                                    _frozen(v * scale), _frozen(f, int), rgba if rgba is not None else explicit,
                                    "mesh", link))
    shapes += link_geometry(chain, length, bodies=fallback)
    return shapes


def build_scene(robot, *, geometry: str = "auto", package_dirs=(), max_triangles: int = MAX_TRIANGLES,
                max_scene_bytes: int = MAX_SCENE_BYTES) -> Scene:
    """The shapes the viewer draws for *robot* (module docstring).

    Parameters
    ----------
    robot : Robot
        Every parameter must have a value.
    geometry : {"auto", "visuals", "links"}, keyword-only
        ``"visuals"``: the URDF's visual elements (an error for a robot that is not a URDF file
        with visuals); ``"links"``: link geometry; ``"auto"``: visuals where there are any.
    package_dirs : iterable of path-like, keyword-only
        Where ``package://`` meshes are looked for besides the directories above the URDF file
        (:func:`resolve_mesh_path`).
    max_triangles : int, keyword-only
        The scene's triangle budget.
    max_scene_bytes : int, keyword-only
        The most bytes of mesh files read for the scene (each file once).

    Returns
    -------
    Scene

    Warns
    -----
    MeshWarning
        For each mesh that could not be found or read (drawn as a primitive).
    """
    if geometry not in ("auto", "visuals", "links"):
        raise KrondynError(f"geometry: expected 'auto', 'visuals' or 'links', got {geometry!r}")
    chain = chain_numbers(robot)
    length = _scale(chain)
    tool = tool_transform(robot)
    notes: list[str] = []
    shapes = None
    if geometry != "links" and _is_urdf(robot):
        shapes = _urdf_shapes(robot, chain, length, package_dirs, max_triangles, max_scene_bytes, notes)
    if shapes is None and geometry == "visuals":
        raise KrondynError(f"{robot.source}: no URDF visuals to draw (use the link geometry)")
    origin = "urdf visuals" if shapes is not None else "link geometry"
    if shapes is None:
        shapes = link_geometry(chain, length)
    return Scene(name=robot.name, chain=chain, tool=None if tool is None else _frozen(tool), shapes=tuple(shapes),
                 origin=origin, length=length, warnings=tuple(notes))
