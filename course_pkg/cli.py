"""``python -m course_pkg``: reproduce, bench, grade, exercises (COURSE.md "Command-line contract")."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from course_pkg import CHAPTERS, chapter_module


class _Parser(argparse.ArgumentParser):
    """Bad options end with one line on stderr and exit code 2 (not a usage wall)."""

    def error(self, message):
        self.exit(2, f"{self.prog}: error: {message} (see --help)\n")


_chapter_module = chapter_module  # a module-level name, so tests can stand in for it


def chapters_with(part: str) -> list[str]:
    return [c for c in CHAPTERS if _chapter_module(c, part) is not None]


def _fail(message: str) -> int:
    print(f"course_pkg: error: {message}", file=sys.stderr)
    return 2


def _cmd_reproduce(args) -> int:
    from course_pkg.report import table

    if args.list:
        available = chapters_with("reproduce")
        print(json.dumps(available) if args.json else "\n".join(available))
        return 0
    if not args.chapter:
        return _fail("reproduce needs a CHAPTER or --list")
    module = _chapter_module(args.chapter, "reproduce")
    if module is None:
        return _fail(f"chapter {args.chapter!r} has no reproduction yet (available: {', '.join(chapters_with('reproduce')) or 'none'})")
    if args.scheduler:
        import inspect

        from course_pkg.parallel import executor

        if "executor" not in inspect.signature(module.reproduce).parameters:
            return _fail(f"chapter {args.chapter!r} cannot run its sweep on a scheduler yet")
        with executor(scheduler=args.scheduler) as pool:
            rows = [r.as_dict() for r in module.reproduce(quick=args.quick, executor=pool)]
    else:
        rows = [r.as_dict() for r in module.reproduce(quick=args.quick)]
    if args.json:
        print(json.dumps({"chapter": args.chapter, "rows": rows}, indent=1))
    else:
        print(table(rows, ["id", "kind", "quantity", "unit", "paper", "ours", "criterion", "ok"]))
    return 0


def _cmd_bench(args) -> int:
    from course_pkg.report import table

    chapters = [args.chapter] if args.chapter else chapters_with("bench")
    rows = []
    for chapter in chapters:
        module = _chapter_module(chapter, "bench")
        if module is None:
            return _fail(f"chapter {chapter!r} has no benchmarks yet (available: {', '.join(chapters_with('bench')) or 'none'})")
        for row in module.run(quick=args.quick):
            d = row.as_dict()
            if not args.chapter:
                d["chapter"] = chapter
            rows.append(d)
    if args.json:
        print(json.dumps({"chapter": args.chapter, "rows": rows}, indent=1))
    else:
        print(table(rows, (["chapter"] if not args.chapter else []) + ["id", "ours_s", "peer", "peer_s", "ratio", "n"])
              if rows else "no benchmarks yet")
    return 0


def _not_a_notebook(path: str) -> str | None:
    """Why ``path`` is not a notebook file, or None."""
    import nbformat

    try:
        nbformat.reads(Path(path).read_text(encoding="utf-8"), as_version=4)
    except Exception as exc:
        return f"{type(exc).__name__}"
    return None


def _cmd_grade(args) -> int:
    import secrets

    from course_pkg.checker import notebook_ids
    from course_pkg.grading import (grade_many, read_roster, summary_table, write_csv_long, write_gradebook,
                                    write_gradescope, write_json)

    missing = [p for p in args.notebooks if not Path(p).is_file()]
    if missing:
        return _fail(f"no such notebook: {missing[0]}")
    for p in args.notebooks:
        if _not_a_notebook(p):
            return _fail(f"not a notebook: {p} (not readable as .ipynb JSON)")
    if args.notebook is not None and args.notebook not in notebook_ids():
        return _fail(f"unknown notebook {args.notebook!r} (known: {', '.join(notebook_ids())})")
    try:
        roster = read_roster(args.roster) if args.roster else None
    except ValueError as exc:
        return _fail(str(exc))
    seed = secrets.randbits(32) if args.seed is None else args.seed
    try:
        reports = grade_many(args.notebooks, timeout=args.timeout, jobs=args.jobs, seed=seed,
                             progress=not args.no_progress, notebook_id=args.notebook, scheduler=args.scheduler)
    except ValueError as exc:
        return _fail(str(exc))
    except OSError as exc:  # the scheduler could not be reached
        return _fail(f"scheduler {args.scheduler}: {exc}")
    if args.json:
        write_json(reports, args.json, seed=seed)
    if args.csv:
        write_gradebook(reports, args.csv, roster)
    if args.csv_long:
        write_csv_long(reports, args.csv_long, roster)
    if args.gradescope:
        write_gradescope(reports, args.gradescope, roster)
    print(summary_table(reports, roster))
    for r in reports:  # what happened to the notebook itself (a cell raised, the kernel died...)
        if r.message:
            line = f"{Path(r.path).name}: {r.message}"
            print(line if len(line) <= 100 else line[:99] + "…")
    return 0


def _cmd_exercises(args) -> int:
    from course_pkg import notebooks

    if args.action in ("release", "autograder") and not args.target:
        return _fail(f"exercises {args.action} needs a {'DIR' if args.action == 'release' else 'NOTEBOOK'}")
    if args.action == "release":
        from course_pkg.grading.bundles import release

        try:
            written = release(args.target)
        except ValueError as exc:
            return _fail(str(exc))
        print(f"student bundle in {args.target}: {len(written)} files (no solutions/)")
        return 0
    if args.action == "autograder":
        from course_pkg.checker import notebook_ids
        from course_pkg.grading.bundles import autograder

        if not args.out:
            return _fail("exercises autograder needs --out FILE.zip")
        notebook_id = args.target
        if notebook_id.endswith(".ipynb"):
            if not Path(notebook_id).is_file() or _not_a_notebook(notebook_id):
                return _fail(f"not a notebook: {notebook_id}")
            import nbformat

            course = nbformat.read(notebook_id, as_version=4).metadata.get("course", {})
            notebook_id = course.get("notebook", "") if isinstance(course, dict) else ""
        if notebook_id not in notebook_ids():
            return _fail(f"unknown notebook {notebook_id!r} (known: {', '.join(notebook_ids())})")
        autograder(notebook_id, args.out)
        print(f"Gradescope autograder for notebook {notebook_id!r}: {args.out}")
        return 0
    if args.action == "build":
        for name in notebooks.build():
            print(f"exercises/{name}")
        return 0
    problems = notebooks.stale()
    if problems:
        for p in problems:
            print(p, file=sys.stderr)
        print("exercises/ is stale: run `python -m course_pkg exercises build` and commit", file=sys.stderr)
        return 1
    print("exercises/ is up to date with solutions/")
    return 0


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {text}")
    return value


GRADE_HELP = """Grade student notebooks. Each notebook runs in its own fresh, sandboxed kernel, in a
scratch copy of its folder, within --timeout; then the grader calls each exercise's function on
test inputs drawn from a seed the notebook never sees and compares the answers with the package's
reference, computed outside the student's kernel.

Per notebook the report holds its status (ok, error, timeout), its total, its flags (the solution
notebook handed in), and per exercise a status with points and a message:
  passed, failed (the failing cases: input, expected, returned), not_attempted, error, timeout,
  used_reference   the function called the package's answer (0 for those cases),
  copied_reference its source is the reference's with names and layout changed (0, to review),
  tampered         it switched off or forged the grader's watching (0).
Answers that need no understanding (always ValueError, zeros, ones, the input, a constant) earn 0.

Exit code 0 when grading ran, whatever the scores; 2 on a bad argument (a file that is not a
notebook, an unknown --notebook id, a bad option)."""
def _cmd_restaurant(args) -> int:
    from course_pkg.restaurant.boss import serve

    try:
        serve(args.port, args.db, simulate=args.simulate, speed=args.speed, localize=not args.no_localize)
    except (ValueError, OSError) as exc:
        return _fail(str(exc))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from course_pkg.grading import DEFAULT_TIMEOUT

    parser = _Parser(prog="python -m course_pkg", description="The course's command line.")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")

    p = sub.add_parser("reproduce", help="re-run a chapter's simulations; each figure of the paper beside ours")
    p.add_argument("chapter", nargs="?", choices=CHAPTERS, metavar="CHAPTER", help=f"one of: {', '.join(CHAPTERS)}")
    p.add_argument("--list", action="store_true", help="the chapters that have reproductions")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quick", action="store_true", help="smaller sweeps (for a first look)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run the chapter's sweep on the Dask cluster at ADDRESS (same rows as a local run)")
    p.set_defaults(func=_cmd_reproduce)

    p = sub.add_parser("bench", help="a chapter's benchmarks, side by side with the peer in the same run")
    p.add_argument("chapter", nargs="?", choices=CHAPTERS, metavar="CHAPTER", help=f"one of: {', '.join(CHAPTERS)} (default: all)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--quick", action="store_true", help="fewer repetitions")
    p.set_defaults(func=_cmd_bench)

    p = sub.add_parser("grade", help="grade student notebooks, each in a fresh sandboxed kernel",
                       description=GRADE_HELP, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("notebooks", nargs="+", metavar="NOTEBOOK")
    p.add_argument("--json", metavar="FILE", help="write the full report as JSON (COURSE.md's format, with the seed)")
    p.add_argument("--csv", metavar="FILE", help="write the gradebook: one row per notebook, a column per exercise")
    p.add_argument("--csv-long", metavar="FILE", help="write one row per notebook and exercise, with the messages")
    p.add_argument("--gradescope", metavar="DIR", help="write DIR/<student>/results.json in Gradescope's format")
    p.add_argument("--roster", metavar="CSV", help="student ids: a CSV with columns file,student (default: file names)")
    p.add_argument("--timeout", type=_positive_float, default=DEFAULT_TIMEOUT, metavar="S",
                   help=f"time limit for running one notebook (default {DEFAULT_TIMEOUT:g} s)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--jobs", type=_positive_int, default=1, metavar="N", help="notebooks graded at once, here")
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="grade on the Dask cluster at ADDRESS (tcp://host:port), one notebook per task")
    p.add_argument("--notebook", metavar="ID", default=None,
                   help="grade every notebook as this assignment (e.g. tools), whatever its metadata says")
    p.add_argument("--seed", type=int, default=None, help="the seed of the test inputs (default: a fresh secret one)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=_cmd_grade)

    p = sub.add_parser("exercises", help="build exercises/ from solutions/ or check it; the student bundle; "
                                         "a Gradescope autograder")
    p.add_argument("action", choices=["build", "check", "release", "autograder"])
    p.add_argument("target", nargs="?", metavar="DIR|NOTEBOOK",
                   help="release: the folder to write; autograder: the exercise notebook (or its id)")
    p.add_argument("--out", metavar="FILE.zip", help="autograder: the bundle to write")
    p.set_defaults(func=_cmd_exercises)

    p = sub.add_parser("restaurant", help="the restaurant chapter's Boss node as an HTTP service")
    rsub = p.add_subparsers(dest="action", required=True, parser_class=_Parser, metavar="ACTION")
    r = rsub.add_parser("serve", help="serve the Boss node on 127.0.0.1 (POST /orders, GET /orders/ID, ...)")
    r.add_argument("--port", type=int, required=True, help="TCP port on 127.0.0.1 (0: a free one, printed)")
    r.add_argument("--db", required=True, metavar="FILE", help="the SQLite file of the orders (created if missing)")
    r.add_argument("--simulate", action="store_true", help="the three simulated robots serve the orders")
    r.add_argument("--speed", type=_positive_float, default=20.0, metavar="X",
                   help="with --simulate: simulated seconds per wall second (default 20)")
    r.add_argument("--no-localize", action="store_true",
                   help="with --simulate: the robots plan from their true poses, not their AMCL estimates (faster)")
    r.set_defaults(func=_cmd_restaurant)
    return parser


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    return args.func(args)
