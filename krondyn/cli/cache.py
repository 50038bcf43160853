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

    root = cache.open_root(args.cache_dir)
    if args.action == "clear":
        count = cache.clear(root)
        if args.format == "json":
            print(json.dumps({"root": str(root), "removed": count}))
        else:
            print(f"removed {count} entr{'y' if count == 1 else 'ies'} from {root}")
        return 0
    info = cache.info(root)
    if args.format == "json":
        print(json.dumps(info, indent=1))
        return 0
    print(f"cache: {info['root']} ({len(info['entries'])} entr{'y' if len(info['entries']) == 1 else 'ies'}, "
          f"{_human(info['size'])})")
    for e in info["entries"]:
        free = f", free={len(e['free'])}" if e.get("free") else ""
        print(f"  {e['key'][:16]}  {e['robot'] or '?':<14} {e['backend'] or '?':<6} {_human(e['size']):>9}  "
              f"{e['created'] or '?'}  krondyn {e['krondyn'] or '?'}{free}  [{e['status']}]")
    return 0
