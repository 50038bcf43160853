"""``krondyn robots``: list the built-in robots."""
from __future__ import annotations


def add_parser(sub, name):
    p = sub.add_parser(name, help="list the built-in robots and where their numbers come from")
    p.add_argument("--format", choices=["text", "json"], default="text")
    return p


def _source(name: str) -> str:
    """The ``source:`` line of a built-in robot file (where its numbers come from)."""
    import yaml

    from ..robots import builtin_path
    data = yaml.safe_load(builtin_path(name).read_text(encoding="utf-8"))
    return str(data.get("source", "")).strip() or "(not given)"


def run(args):
    import json
    import warnings

    from ..errors import PhysicalWarning
    from ..io.loader import load
    from ..robots import builtin_names, builtin_path

    rows = []
    for name in builtin_names():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", PhysicalWarning)
            robot = load(name)
        joints = "".join("R" if link.joint.value == "revolute" else "P" for link in robot.links)
        rows.append({"name": name, "dof": robot.n, "joints": joints,
                     "convention": robot.convention.value if robot.convention else "general",
                     "source": _source(name),
                     "file": str(builtin_path(name))})
    if args.format == "json":
        print(json.dumps(rows, indent=2))
    else:
        for r in rows:
            print(f"{r['name']:<14} {r['dof']} DOF  {r['joints']:<8} {r['convention']:<9} {r['file']}")
            print(f"{'':<14} source: {r['source']}")
    return 0
