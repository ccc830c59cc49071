"""
List the teaching sessions (their stores under ~/.ros/pbd/sessions), show or remove one.

    pbd sessions                 every session, the last used first
    pbd sessions show ID         one session: its details and files
    pbd sessions rm ID           delete a session's folder (refused while in use)
    pbd sessions --json          the same data as JSON
    pbd sessions --prune --keep 5 [--dry-run]          remove all but the 5 last used
    pbd sessions --prune --older-than 7d [--dry-run]   remove those unused for 7 days

A session is one teaching of one task (pbd_tools.session_folders): each launch of
teach.launch.yaml or console.launch.yaml starts a fresh one unless one is named, and
naming it resumes it with its stored demonstrations:

    pbd launch pbd_sim teach.launch.yaml session:=ID

The demonstration counts are read from each learner.sqlite3 read-only, so listing is
safe while a graph is teaching; "-" means the session has no learner store.
ROS_HOME moves the folder, as for every ROS 2 tool.

--prune removes sessions by a keep count (the last used are kept) and/or an age since
their last use (90m, 12h, 7d, 2w; with both, a session goes only when both say so);
--dry-run lists them without removing anything. A session whose files a process has
open (a running graph) is never pruned: it is listed as in use.
"""
from __future__ import annotations

import json
import sys

from .. import session_folders
from ..api import UsageError


def add_arguments(parser) -> None:
    parser.add_argument("action", nargs="?", default="list", choices=("list", "show", "rm"),
                        help="list (default), show ID, or rm ID")
    parser.add_argument("session", nargs="?", metavar="ID", help="session id (show, rm)")
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument("--force", action="store_true",
                        help="rm: delete even while processes have its files open")
    parser.add_argument("--prune", action="store_true",
                        help="remove old sessions (with --keep and/or --older-than)")
    parser.add_argument("--keep", type=int, metavar="N",
                        help="--prune: keep the N last used sessions")
    parser.add_argument("--older-than", metavar="AGE",
                        help="--prune: remove sessions unused for AGE (90m, 12h, 7d, 2w)")
    parser.add_argument("--dry-run", action="store_true",
                        help="--prune: list what would be removed, remove nothing")


def prune(args) -> int:
    """Run ``pbd sessions --prune``: remove (or list) old sessions, never ones in use."""
    if args.action != "list" or args.session:
        raise UsageError("--prune takes no action or session id")
    if args.keep is None and args.older_than is None:
        raise UsageError("--prune needs --keep N and/or --older-than AGE")
    try:
        older = None if args.older_than is None else session_folders.parse_age(args.older_than)
        done = session_folders.prune_sessions(keep=args.keep, older_than=older,
                                              dry_run=args.dry_run)
    except ValueError as err:
        raise UsageError(str(err)) from None
    verb = "would remove" if args.dry_run else "removed"
    if args.json:
        print(json.dumps({verb.replace(" ", "_"): [i.as_dict() for i in done.removed],
                          "in_use": [{**i.as_dict(), "processes": pids}
                                     for i, pids in done.in_use]}, indent=1))
        return 0
    for info in done.removed:
        print(f"{verb} {info.session_id}  (last used {info.last_used}, "
              f"{size_text(info.size)})")
    for info, pids in done.in_use:
        print(f"kept {info.session_id}: in use by process(es) {', '.join(map(str, pids))}")
    if not done.removed and not done.in_use:
        print("nothing to prune")
    return 0


def size_text(size: int) -> str:
    """Return a byte count as ``ls -h`` would (``812 B``, ``1.4 KiB``)."""
    value = float(size)
    for unit in ("B", "KiB", "MiB"):
        if value < 1024:
            return f"{int(value)} B" if unit == "B" else f"{value:.1f} {unit}"
        value /= 1024
    return f"{value:.1f} GiB"


def table(infos: list[session_folders.SessionInfo]) -> str:
    """Return the sessions as aligned columns under a header line."""
    header = ("SESSION", "CREATED", "LAST USED", "TASK", "STRATEGY", "DEMOS", "SIZE")
    rows = [header] + [
        (i.session_id, i.created, i.last_used, i.task or "-", i.strategy or "-",
         "-" if i.demonstrations is None else str(i.demonstrations), size_text(i.size))
        for i in infos]
    widths = [max(len(row[k]) for row in rows) for k in range(len(header))]
    return "\n".join("  ".join(cell.ljust(w) for cell, w in zip(row, widths)).rstrip()
                     for row in rows)


def main(args) -> int:
    if args.prune:
        return prune(args)
    if args.keep is not None or args.older_than is not None or args.dry_run:
        raise UsageError("--keep, --older-than and --dry-run go with --prune")
    if args.action == "list":
        if args.session:
            print("pbd sessions: 'list' takes no session id (use 'show ID')", file=sys.stderr)
            return 2
        infos = session_folders.list_sessions()
        if args.json:
            print(json.dumps([i.as_dict() for i in infos], indent=1))
        elif infos:
            print(table(infos))
        else:
            print(f"no sessions in {session_folders.sessions_root()}")
        return 0
    if not args.session:
        print(f"pbd sessions: '{args.action}' needs a session id", file=sys.stderr)
        return 2
    try:
        info = session_folders.session_info(args.session)
        if args.action == "rm":
            print(f"removed {session_folders.remove_session(args.session, force=args.force)}")
            return 0
    except (ValueError, FileNotFoundError, RuntimeError) as err:
        print(f"pbd sessions: {err}", file=sys.stderr)
        return 1
    files = sorted(p.relative_to(info.path).as_posix() for p in info.path.rglob("*")
                   if p.is_file())
    if args.json:
        print(json.dumps({**info.as_dict(), "files": files}, indent=1))
        return 0
    demos = "-" if info.demonstrations is None else info.demonstrations
    for label, value in (("Session", info.session_id), ("Folder", info.path),
                         ("Created", info.created), ("Last used", info.last_used),
                         ("Task", info.task or "-"), ("Strategy", info.strategy or "-"),
                         ("Demonstrations", demos), ("Size", size_text(info.size)),
                         ("Files", ", ".join(files) or "-")):
        print(f"{label + ':':16s}{value}")
    print(f"Resume with: pbd launch pbd_sim teach.launch.yaml session:={info.session_id}")
    return 0
