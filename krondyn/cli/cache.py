"""``krondyn cache info|clear``: the on-disk cache of compiled models."""
from __future__ import annotations


def add_parser(sub, name):
    p = sub.add_parser(name, help="show or clear the cache of compiled numeric models")
    p.add_argument("action", choices=["info", "clear"], help="info: list the entries; clear: remove them all")
    p.add_argument("--cache-dir", metavar="DIR",
                   help="the cache root (default: $KRONDYN_CACHE_DIR or the user's cache directory)")
    p.add_argument("--format", choices=["text", "json"], default="text")
    return p


def _human(size: int) -> str:
    for unit in ("B", "kB", "MB", "GB"):
        if size < 1024 or unit == "GB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.1f} {unit}"
        size /= 1024
    return f"{size} B"


def run(args):
    import json

    from ..codegen import cache

    from ..errors import printable

    root = cache.open_root(args.cache_dir)
    if args.action == "clear":
        res = cache.clear(root)
        count = res["removed"]
        if args.format == "json":
            print(json.dumps({"root": str(root), **res}))
        else:
            print(f"removed {count} entr{'y' if count == 1 else 'ies'} and {res['leftovers_removed']} "
                  f"leftover temporary director{'y' if res['leftovers_removed'] == 1 else 'ies'} from {root}")
            if res["failed"]:
                print(f"krondyn: error: could not remove {res['failed']} item(s) from {root} "
                      "(read-only, or not ours)", file=__import__("sys").stderr)
        return 1 if res["failed"] else 0
    info = cache.info(root)
    if args.format == "json":
        print(json.dumps(info, indent=1))
        return 0
    left = f", {info['leftovers']} leftover temporary director{'y' if info['leftovers'] == 1 else 'ies'} " \
           f"({_human(info['leftover_size'])}; 'krondyn cache clear' removes them)" if info["leftovers"] else ""
    print(f"cache: {info['root']} ({len(info['entries'])} entr{'y' if len(info['entries']) == 1 else 'ies'}, "
          f"{_human(info['size'])}{left})")
    for e in info["entries"]:
        free = f", free={len(e['free'])}" if isinstance(e.get("free"), list) and e['free'] else ""
        robot = printable(e["robot"] or "?", limit=40)
        print(f"  {e['key'][:16]}  {robot:<14} {printable(e['backend'] or '?', limit=10):<6} "
              f"{_human(e['size']):>9}  {printable(e['created'] or '?', limit=40)}  "
              f"krondyn {printable(e['krondyn'] or '?', limit=20)}{free}  [{e['status']}]")
    return 0
