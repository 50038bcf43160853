"""``krondyn info ROBOT``: the links, joints, frames, parents and limits of a robot, and its
coordinate order, with the tree drawn in text.

For a URDF the whole tree is drawn (fixed joints, joints held at zero, links above the base),
the modelled chain marked with its coordinates q1..qn; a tree that branches without ``--tip``
is drawn with no chain and the candidate tips (every leaf link, the ones with the most moving
joints first). Nothing is derived or compiled: this is a description of the input.
"""
from __future__ import annotations

from ..errors import printable

from . import robot_arguments

#: the tree drawing indents at most this many levels (deeper lines say their depth instead),
#: so that a 4096-link chain prints in linear size (docs/security.md)
MAX_INDENT = 40


def add_parser(sub, name):
    p = sub.add_parser(name, help="list a robot's links, joints, frames, parents, limits and coordinate "
                                  "order, with its tree drawn in text (a URDF: the whole tree, the "
                                  "modelled chain marked, candidate tips)")
    robot_arguments(p)
    return p


def _num(x) -> str:
    try:
        return f"{float(x):.6g}"
    except (TypeError, RuntimeError, ValueError):
        return printable(str(x), limit=60)


def _limits(link) -> tuple[str, str]:
    unit = "rad" if link.joint.value == "revolute" else "m"
    lim = link.limits
    pos = f"{lim.position[0]:.6g} … {lim.position[1]:.6g} {unit}" if lim is not None and lim.position else "-"
    vel = f"{lim.velocity:.6g} {unit}/s" if lim is not None and lim.velocity else "-"
    return pos, vel


def chain_rows(robot, joint_names=None) -> list[str]:
    """The chain as a table in coordinate order: q_i, joint, type, axis, link (frame i), parent frame,
    position and velocity limits."""
    names = joint_names or [f"joint {i}" for i in range(1, len(robot.links) + 1)]
    rows = [("coordinate", "joint", "type", "axis", "link = frame i", "parent frame", "position limits",
             "velocity limit")]
    for i, (link, joint) in enumerate(zip(robot.links, names), start=1):
        p = robot.parents[i - 1]
        parent = "0 (base)" if p is None else f"{p + 1} ({robot.links[p].name})"
        rows.append((coordinate_text(robot, i - 1), joint, link.joint.value, " ".join(_num(a) for a in link.axis),
                     f"{i} ({link.name})", parent, *_limits(link)))
    rows = [tuple(printable(c, limit=80) for c in r) for r in rows]
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    return ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]


def coordinate_text(robot, i: int) -> str:
    """What moves link *i* (0-based): ``q3``, or for a mimic joint ``-0.7·q1 + 0.2 (mimics NAME)``."""
    c = robot.coordinate_of[i]
    m = robot.links[i].mimic
    if m is None:
        return f"q{c + 1}"
    a, b = float(m.multiplier), float(m.offset)
    text = ("" if a == 1 else "-" if a == -1 else f"{a:.6g}·") + f"q{c + 1}"
    if b:
        text += f" {'+' if b > 0 else '-'} {abs(b):.6g}"
    return f"{text} (mimics {robot.links[m.leader].name})"


def _tool_line(robot, tool_link=None) -> str:
    import symengine as se
    T = robot.tool
    values = {se.Symbol(k): v for k, v in robot.values.items()}
    try:
        xyz = [float((se.Integer(0) + T[r][3]).subs(values)) for r in range(3)]
        offset = "offset xyz = (" + ", ".join(f"{x:.6g}" for x in xyz) + ") m in frame n"
    except (TypeError, RuntimeError, ValueError):
        offset = "offset symbolic"
    where = f" ({printable(tool_link)})" if tool_link else ""
    return f"tool frame{where}: fixed to frame {len(robot.links)} ({printable(robot.links[-1].name)}), {offset}"


def base_line(robot) -> str:
    """What the base is: fixed to the world, or floating (its body's mass, nq, nv and the order of q, v)."""
    if not robot.floating:
        return "base: fixed to the world (frame 0)"
    inertial = robot.base.inertial
    mass = "massless" if inertial is None else f"mass {_num(inertial.mass.subs(_values(robot)))} kg"
    return (f"base: floating ({printable(robot.base.name, limit=120)}, {mass}; Pinocchio's free-flyer): "
            f"nq = {robot.nq}, nv = {robot.nv}; q = (x, y, z, qx, qy, qz, qw, q1..q{robot.n}) with the "
            f"position and quaternion of the base in the world, v = (vx, vy, vz, wx, wy, wz, qd1..qd{robot.n}) "
            "with the base's velocities in the base frame; gravity in the world frame")


def _values(robot):
    import symengine as se
    return {se.Symbol(k): v for k, v in robot.values.items()}


def _builtin_tree(robot) -> list[str]:
    """The links drawn by depth (a chain: one indent per link), the tool below link n."""
    lines = ["base (frame 0)"]

    def pad(depth):
        return "    " * depth if depth <= MAX_INDENT else f"[depth {depth + 1}] "
    depth = [0] * len(robot.links)          # one per joint (a mimic joint has no coordinate)
    for i, link in enumerate(robot.links, start=1):
        p = robot.parents[i - 1]
        depth[i - 1] = 0 if p is None else depth[p] + 1
        lines.append(f"{pad(depth[i - 1])}└── joint {i} [{link.joint.value}] → {printable(link.name)}   "
                     f"{coordinate_text(robot, i - 1)}")
    lines.append(f"{pad(depth[-1] + 1)}└── [fixed] → tool")
    return lines


def urdf_tree_lines(tree, robot=None, base=None) -> list[str]:
    """The URDF tree drawn in text: one line per joint, ``joint [type, what] → child link``; the
    chain's joints marked with their coordinate (``◀ q3``), moving joints off it ``held at 0``,
    links above the base ``fixed to the world``."""
    chain = {}
    if robot is not None:
        for i, link in enumerate(robot.links, start=1):
            j = tree.parent_joint(link.name)
            if j is not None:
                chain[j.name] = coordinate_text(robot, i - 1).split(" (")[0]
    above = set()
    if base is not None and base != tree.root:
        link = base
        while tree.parent_joint(link) is not None:
            j = tree.parent_joint(link)
            above.add(j.name)
            link = j.parent
    bodies: dict[str, str | None] = {}

    def body_of(link):
        """The chain link whose body *link* belongs to (None: fixed to the world), memoised."""
        path = []
        while link not in bodies:
            j = tree.parent_joint(link)
            if j is None or j.name in chain:
                bodies[link] = None if j is None else j.child
                break
            path.append(link)
            link = j.parent
        for k in path:
            bodies[k] = bodies[link]
        return bodies[link]

    lines = [printable(tree.root, limit=120) + ("   (base, frame 0)" if robot is not None and base in (None, tree.root)
                                                 else "")]
    stack = [(j, 1, "", k == len(tree.children(tree.root)) - 1) for k, j in
             reversed(list(enumerate(tree.children(tree.root))))]
    while stack:
        joint, depth, prefix, last = stack.pop()
        marks = []
        if joint.name in chain:
            marks.append(f"◀ {chain[joint.name]}")
        elif joint.type == "floating" and getattr(robot, "floating", False) and joint.child == robot.base.name:
            marks.append("the floating base (free-flyer: q[0:7], v[0:6])")
        elif joint.type != "fixed" and robot is not None:
            if joint.name in above:
                marks.append("fixed to the world (above the base)")
            else:
                body = body_of(joint.parent)
                world = ("merged into the floating base" if getattr(robot, "floating", False)
                         else "fixed to the world with the base")
                marks.append("held at 0, " + (world if body is None else f"merged into {printable(body, limit=120)}"))
        if joint.mimic:
            marks.append(f"mimics {printable(joint.mimic, limit=80)}")
        if robot is not None and joint.child == base and base != tree.root:
            marks.append("(base, frame 0)")
        lim = ""
        if joint.limits is not None and joint.limits.position:
            lim = f", {joint.limits.position[0]:.4g} … {joint.limits.position[1]:.4g}"
        kind = joint.type + ("" if joint.type == "fixed" else f", axis {' '.join(f'{a:g}' for a in joint.axis)}{lim}")
        shown = prefix if depth <= MAX_INDENT else f"[depth {depth}] "
        lines.append(f"{shown}{'└── ' if last else '├── '}{printable(joint.name, limit=120)} [{kind}] → "
                     f"{printable(joint.child, limit=120)}" + ("   " + "  ".join(marks) if marks else ""))
        kids = tree.children(joint.child)
        child_prefix = prefix + ("    " if last else "│   ") if depth < MAX_INDENT else prefix
        for k in reversed(range(len(kids))):
            stack.append((kids[k], depth + 1, child_prefix, k == len(kids) - 1))
    return lines


def run(args):
    from pathlib import Path

    from ..errors import RobotFileError
    from ..io.files import read_limited
    from ..io.urdf import MAX_BYTES, read_urdf_tree
    from . import load_robot

    suffix = Path(args.robot).suffix.lower()
    is_urdf = suffix == ".urdf" or (suffix == ".xacro" and args.xacro)
    tree = robot = reason = None
    if suffix == ".urdf":
        tree = read_urdf_tree(read_limited(args.robot, args.robot, "URDF file", MAX_BYTES), source=args.robot)
    elif is_urdf:
        from ..io.xacro import expand_xacro
        tree = read_urdf_tree(expand_xacro(args.robot), source=args.robot)
    try:
        robot = load_robot(args)
    except RobotFileError as exc:
        # without --tip, what keeps the whole tree from being modelled (today: a mimic joint) is
        # said below the drawing
        if not (is_urdf and args.tip is None and (exc.field == "--tip" or exc.field.endswith("<mimic>"))):
            raise
        reason = exc.message
    out = []
    if robot is not None:
        kinds = "".join("R" if link.joint.value == "revolute" else "P" for link in robot.links)
        mimics = len(robot.links) - robot.n
        count = (f"{robot.n} joints" if not mimics else
                 f"{len(robot.links)} joints, {mimics} of them mimic joints: {robot.n} coordinates")
        out.append(f"{printable(robot.name)}: {count} ({kinds}), "
                   f"{robot.convention.value + ' DH' if robot.convention else 'general links'}; "
                   f"from {printable(robot.source, limit=200)}")
        out.append(base_line(robot))
    else:
        out.append(f"{printable(tree.name)}: {len(tree.links)} links, {len(tree.joints)} joints; "
                   f"from {printable(tree.source, limit=200)}")
    if tree is not None:
        moving = sum(1 for j in tree.joints.values() if j.type != "fixed")
        out += ["", f"URDF tree ({len(tree.links)} links, {len(tree.joints)} joints, {moving} moving):"]
        floats = robot is not None and robot.floating
        out += urdf_tree_lines(tree, robot, base=robot.base.name if floats else args.base or tree.root)
    else:
        out += ["", "chain:" if robot.is_chain else "tree:"] + _builtin_tree(robot)
    if robot is None:
        out += ["", f"no chain is modelled: {printable(reason, limit=400)}"]
    else:
        names = None
        if tree is not None:
            names = [tree.parent_joint(link.name).name for link in robot.links]
        out += ["", f"coordinates, in this order: q = ({', '.join(f'q{i}' for i in range(1, robot.n + 1))}); "
                    f"link frame i moves with q_i (T_0_i)"]
        out += chain_rows(robot, names)
        tool_link = None
        if tree is not None:
            tool_link = args.tip or tree._fixed_run_end(robot.links[-1].name)
        out += ["", _tool_line(robot, tool_link)]
    if tree is not None:
        base = args.base or tree.root
        if base in tree.links:
            tips = sorted(tree.tips(base), key=lambda t: -t[1])
            leaves = [t for t in tips if t[3]]
            out += ["", f"candidate tips (the {len(leaves)} leaf links below '{printable(base)}', most moving "
                        "joints first; * = a mimic joint on the path, not a chain):"]
            for link, count, usable, _ in leaves:
                out.append(f"  {printable(link, limit=120)} ({count} moving){'' if usable else ' *'}")
    print("\n".join(out))
    return 0
