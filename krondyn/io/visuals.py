r"""The ``<visual>`` elements of a URDF file, for the 3-D viewer (``krondyn view``).

The dynamics reader (:mod:`krondyn.io.urdf`) ignores visuals; this module reads them from the
same text, with the same safe XML parser (:mod:`defusedxml`: no entities, no external
references) and the same number checks. A visual is its link's name, an origin (xyz, rpy)
in the link frame, a geometry and an RGBA colour:

* ``<box size="x y z"/>``, ``<cylinder radius length/>`` (along z, centred),
  ``<sphere radius/>``;
* ``<mesh filename="..." scale="sx sy sz"/>``: *filename* is kept as text
  (``package://PKG/path``, ``file://``, or a path relative to the URDF file) and resolved,
  within the robot's package directories only, by :func:`krondyn.viz.scene.resolve_mesh_path`;
* ``<material name="..."><color rgba="r g b a"/></material>``, inline or by the name of a
  material defined under ``<robot>``; default grey.

At most :data:`MAX_VISUALS` visuals per file. Every error is a one-line
:class:`~krondyn.errors.RobotFileError` naming the file, the link and the element.

>>> v = read_visuals('''<robot name="r"><material name="red"><color rgba="1 0 0 1"/></material>
...   <link name="a"><visual><origin xyz="0 0 0.5"/><geometry><box size="0.1 0.2 1"/></geometry>
...     <material name="red"/></visual></link></robot>''')
>>> v["a"][0].kind, v["a"][0].size, v["a"][0].xyz, v["a"][0].rgba
('box', (0.1, 0.2, 1.0), (0.0, 0.0, 0.5), (1.0, 0.0, 0.0, 1.0))
"""
from __future__ import annotations

from dataclasses import dataclass

from ..errors import RobotFileError
from .urdf import _number, _numbers, _origin, _parse_xml, _single

__all__ = ["Visual", "read_visuals", "MAX_VISUALS", "DEFAULT_RGBA"]

#: at most this many ``<visual>`` elements in a URDF file
MAX_VISUALS = 4096
#: the colour of a visual without a material
DEFAULT_RGBA = (0.7, 0.7, 0.72, 1.0)
#: the longest mesh filename read (characters)
MAX_FILENAME = 4096
_GEOMETRIES = ("box", "cylinder", "sphere", "mesh")


@dataclass(frozen=True)
class Visual:
    """One ``<visual>`` of a URDF link.

    Attributes
    ----------
    link : str
        The link it belongs to.
    index : int
        Its position among the link's visuals.
    xyz, rpy : tuple of 3 float
        Its origin in the link frame.
    kind : {"box", "cylinder", "sphere", "mesh"}
    size : tuple of float
        box (x, y, z); cylinder (radius, length); sphere (radius,); mesh: the scale (sx, sy, sz).
    filename : str or None
        The mesh's filename as the file gives it.
    rgba : tuple of 4 float
    """
    link: str
    index: int
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    kind: str
    size: tuple[float, ...]
    filename: str | None
    rgba: tuple[float, float, float, float]


def _rgba(source, field, material_el, named) -> tuple[float, float, float, float] | None:
    if material_el is None:
        return None
    color = _single(source, field, material_el, "color")
    if color is not None:
        rgba = _numbers(source, f"{field} <color>", color, "rgba", 4, None)
        if rgba is not None:
            if not all(0 <= c <= 1 for c in rgba):
                raise RobotFileError(source, f"{field} <color>", f"rgba: entries must lie in [0, 1], got {rgba}")
            return rgba
    name = (material_el.get("name") or "").strip()
    return named.get(name)


def _positive(source, field, attr, value) -> float:
    if value <= 0:
        raise RobotFileError(source, field, f"{attr}: must be positive, got {value:g}")
    return value


def _geometry(source, field, el):
    geometry = _single(source, field, el, "geometry")
    if geometry is None:
        raise RobotFileError(source, field, "missing <geometry>")
    found = [g for g in geometry if isinstance(g.tag, str) and g.tag in _GEOMETRIES]
    if len(found) != 1:
        raise RobotFileError(source, f"{field} <geometry>",
                             f"expected exactly one of <{'>, <'.join(_GEOMETRIES)}>, got {len(found)}")
    g = found[0]
    where = f"{field} <{g.tag}>"
    if g.tag == "box":
        size = _numbers(source, where, g, "size", 3, None)
        if size is None:
            raise RobotFileError(source, where, "missing attribute size")
        return "box", tuple(_positive(source, where, "size", s) for s in size), None
    if g.tag in ("cylinder", "sphere"):
        attrs = ("radius", "length") if g.tag == "cylinder" else ("radius",)
        values = []
        for attr in attrs:
            text = g.get(attr)
            if text is None:
                raise RobotFileError(source, where, f"missing attribute {attr}")
            values.append(_positive(source, where, attr, _number(source, where, attr, text)))
        return g.tag, tuple(values), None
    filename = (g.get("filename") or "").strip()
    if not filename:
        raise RobotFileError(source, where, "missing attribute filename")
    if len(filename) > MAX_FILENAME:
        raise RobotFileError(source, where, f"filename longer than {MAX_FILENAME} characters")
    scale = _numbers(source, where, g, "scale", 3, (1.0, 1.0, 1.0))
    if not all(s != 0 for s in scale):
        raise RobotFileError(source, where, f"scale: entries must not be zero, got {scale}")
    return "mesh", scale, filename


def read_visuals(text: str | bytes, *, source: str = "<string>") -> dict[str, tuple[Visual, ...]]:
    """The visuals of every link of a URDF text: link name → its visuals, in file order.

    Links without visuals are absent. Raises :class:`RobotFileError` (malformed XML or
    numbers, entities, a geometry other than box / cylinder / sphere / mesh, more than
    :data:`MAX_VISUALS` visuals).
    """
    root = _parse_xml(text, source)
    count = sum(1 for _ in root.iter("visual"))
    if count > MAX_VISUALS:
        raise RobotFileError(source, "<visual>", f"{count} elements, more than {MAX_VISUALS} "
                             "(see docs/security.md)")
    named: dict[str, tuple] = {}
    for m in root.findall("material"):
        name = (m.get("name") or "").strip()
        rgba = _rgba(source, f"<material name='{name}'>", m, {})
        if name and rgba is not None:
            named[name] = rgba
    out: dict[str, tuple[Visual, ...]] = {}
    for link_el in root.findall("link"):
        link = (link_el.get("name") or "").strip()
        visuals = []
        for k, el in enumerate(link_el.findall("visual")):
            field = f"link '{link}' <visual> {k + 1}"
            xyz, rpy = _origin(source, field, el)
            kind, size, filename = _geometry(source, field, el)
            rgba = _rgba(source, f"{field} <material>", _single(source, field, el, "material"), named)
            visuals.append(Visual(link=link, index=k, xyz=xyz, rpy=rpy, kind=kind, size=size,
                                  filename=filename, rgba=rgba or DEFAULT_RGBA))
        if visuals:
            out[link] = tuple(visuals)
    return out
