"""
Compare the learners over many seeds (clean, or with the instructor's mistakes) and write a report.

    pbd compare --seeds 100 --out results/beyond
    pbd compare --suite mistakes --seeds 100 --out results/mistakes
    pbd compare --mistakes 1 --learner robust,cleanlab --seeds 20 --out /tmp/one

Without error options, runs every learner of pbd_sim.experiments.beyond on the 5 tasks x
--seeds seeds with the random instructor (active learners: scenes proposed by the robot
from a pool), and writes beyond.json (every run and the summary), beyond.md (the table)
and beyond.png (the exact-recovery curves and the distribution of demonstrations to the
exact set) into --out.

With --mistakes N (N wrong placements among the first 12 demonstrations), --mistake-rate
P (each placement wrong with probability P) or --misread-rate P (each attribute value
read wrongly with probability P; with --misread-attribute NAMES only the values of those
attributes, such as bounding_color: a camera that confuses two shades), runs the learners
of pbd_sim.experiments.mistakes under that one error model; --suite mistakes runs its
fixed conditions (clean, one mistake, rate 0.05, two misread rates) with the learners, the
cleanlab peer and the corrections loop each is meant for. Both write mistakes.json
(configuration, summary, every run), mistakes.md (the headline numbers with their targets,
and the tables) and mistakes.png.

With --observer camera (--camera-noise none, realistic or hard; default realistic), runs
the learners paper, jmi, exact and robust, clean and with one wrong placement
(pbd_sim.experiments.mistakes.camera; --mistakes N or --mistake-rate P instead of the
one), on the same seeds twice: with the world's truth as the observer and with the camera's
(each demonstration rendered in pybullet under the preset, perceived from its pixels,
observed), and writes compare-camera-PRESET.json, .md and .png into --out (default
results/perception). --observer truth (the default) is the runs above.

--jobs N runs the jobs in N processes on this machine; --scheduler ADDRESS runs them on the
workers of a Dask distributed cluster (docs/cli.md, "Experiments on a cluster"), and says
how many jobs were rerun when a worker was lost. Results depend only on the options, not on
the workers (apart from the measured times).
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path
import shlex
import sys
import time

from .. import matching_task as mt
from ..camera import CAMERA_NOISE
from ..experiments import beyond, mistakes
from ..experiments.camera_rig import RENDERERS
from ..experiments.mistakes import camera
from ..experiments.runner import (add_worker_arguments, ClusterError, Workers,
                                  workers_from)

ERROR_OPTIONS = ("mistakes", "mistake_rate", "misread_rate")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default=None,
                        help="output folder (default results/beyond, or results/mistakes "
                             "with errors)")
    parser.add_argument("--seeds", type=int, default=100, help="seeds per task (default 100)")
    parser.add_argument("--suite", choices=("beyond", "mistakes"), default=None,
                        help="beyond (the default without error options): clean teaching; "
                             "mistakes: the conditions of the mistakes experiment")
    parser.add_argument("--mistakes", type=int, default=None, metavar="N",
                        help="N wrong placements at random among the first 12 "
                             "demonstrations")
    parser.add_argument("--mistake-rate", type=float, default=None, metavar="P",
                        help="each placement wrong with probability P")
    parser.add_argument("--misread-rate", type=float, default=None, metavar="P",
                        help="each attribute value the observer reads is the other one "
                             "with probability P")
    parser.add_argument("--misread-attribute", default=None, metavar="NAMES",
                        help="with --misread-rate: misread only the values of these "
                             "attributes (comma-separated, of "
                             f"{', '.join(mt.ATTRIBUTES[:5])}, f1..f10)")
    parser.add_argument("--executions", type=int, default=40,
                        help="executions per corrections / re-demonstration loop "
                             "(default 40)")
    parser.add_argument("--demos", type=int, default=None,
                        help="demonstrations per passive run (default 24; --suite mistakes: "
                             "each condition's own)")
    parser.add_argument("--active-demos", type=int, default=12,
                        help="demonstrations per active run (default 12)")
    parser.add_argument("--pool", type=int, default=32,
                        help="candidate scenes the robot chooses each proposal from (default 32)")
    parser.add_argument("--questions", type=int, default=2,
                        help="questions per demonstration for exact+active+ask and "
                             "robust+ask (default 2)")
    parser.add_argument("--search-steps", type=int, default=None, metavar="N",
                        help="with error options or --suite mistakes: stop each update of "
                             "robust after N steps of its search, not certain (default: no "
                             "limit); the same on every machine")
    parser.add_argument("--learner", action="append", dest="learners", metavar="NAME",
                        help="learner to run (repeatable or comma-separated; default all)")
    parser.add_argument("--observer", choices=("truth", "camera"), default="truth",
                        help="who reads the demonstrations: the world's truth (default) or "
                             "the camera, through rendering and perception, beside the truth")
    parser.add_argument("--camera-noise", choices=CAMERA_NOISE, default=None,
                        help="with --observer camera: the camera's preset (default realistic)")
    parser.add_argument("--renderer", choices=RENDERERS, default=None,
                        help="with --observer camera: pybullet's renderer (default auto: "
                             "EGL where it loads, else tiny, TinyRenderer)")
    add_worker_arguments(parser, default_jobs=2)


def _fail(message: str) -> int:
    print(f"pbd compare: {message}", file=sys.stderr)
    return 2


def _learners(args, known: tuple[str, ...]) -> tuple[str, ...]:
    """Return the --learner names (default: all of ``known``)."""
    return tuple(s for item in (args.learners or [",".join(known)])
                 for s in item.split(",") if s)


def main(args: argparse.Namespace) -> int:
    try:
        workers = workers_from(args, default_jobs=2)
    except ValueError as e:
        return _fail(str(e))
    try:
        return _run(args, workers)
    except ClusterError as e:        # the cluster failed the run: no results written
        print(f"pbd compare: {e}", file=sys.stderr)
        return 1


def _run(args: argparse.Namespace, workers: Workers) -> int:
    errors = [n for n in ERROR_OPTIONS if getattr(args, n) is not None]
    mistakes_run = args.suite == "mistakes" or bool(errors)
    if args.misread_attribute is not None and args.misread_rate is None:
        return _fail("--misread-attribute chooses which values --misread-rate P misreads: "
                     "give both")
    if args.search_steps is not None and (args.observer == "camera" or not mistakes_run):
        return _fail("--search-steps limits robust in the mistakes runs (error options or "
                     "--suite mistakes, the world's truth as the observer)")
    if args.observer == "camera":
        return _camera(args, workers, errors)
    for name in ("camera_noise", "renderer"):
        if getattr(args, name) is not None:
            return _fail(f"--{name.replace('_', '-')} is for --observer camera")
    if args.suite is not None and errors:
        return _fail(f"--{errors[0].replace('_', '-')} chooses one error model; "
                     f"--suite {args.suite} runs its own conditions")
    if mistakes_run:
        return _mistakes(args, workers)
    return _beyond(args, workers)


def _beyond(args: argparse.Namespace, workers: Workers) -> int:
    """Run the clean comparison of pbd_sim.experiments.beyond."""
    learners = _learners(args, beyond.LEARNERS)
    unknown = [s for s in learners if s not in beyond.LEARNERS]
    if unknown:
        return _fail(f"unknown learner {', '.join(unknown)}; choose from "
                     f"{', '.join(beyond.LEARNERS)}")
    args.demos = 24 if args.demos is None else args.demos
    args.out = args.out or "results/beyond"
    for name in ("seeds", "demos", "active_demos", "pool"):
        if getattr(args, name) < 1:
            return _fail(f"--{name.replace('_', '-')} must be at least 1")
    if args.questions < 0:
        return _fail("--questions cannot be negative")
    command = (f"./pbd compare --seeds {args.seeds} --out {shlex.quote(args.out)} "
               f"--demos {args.demos} --active-demos {args.active_demos} --pool {args.pool} "
               f"--questions {args.questions} --learner {','.join(learners)}")
    tasks = tuple(mt.TASKS)
    t0 = time.perf_counter()
    runs = beyond.run_all(args.seeds, tasks=tasks, n_demos=args.demos,
                          n_active=args.active_demos, pool=args.pool,
                          questions=args.questions, learners=learners, workers=workers)
    config = {"command": command, "seeds": args.seeds, "tasks": list(tasks),
              "demos": args.demos, "active_demos": args.active_demos, "pool": args.pool,
              "questions": args.questions, "learners": list(learners),
              "wall_seconds": round(time.perf_counter() - t0, 1)}
    beyond.write_outputs(runs, Path(args.out), seeds=args.seeds, tasks=tasks, config=config)
    print((Path(args.out) / "beyond.md").read_text())
    print(f"wrote {args.out}/beyond.json, beyond.md, beyond.png "
          f"in {config['wall_seconds']} s")
    if workers.note():
        print(workers.note())
    return 0


def _conditions(args: argparse.Namespace, learners: tuple[str, ...],
                confined: tuple[str, ...] = ()):
    """
    Return the conditions to run.

    The suite's (each with the chosen learners it runs), or the one the error options describe
    (misreading only the attributes ``confined``, when there are any).
    """
    if args.suite == "mistakes":
        out = []
        for c in mistakes.SUITE:
            mine = tuple(lr for lr in c.learners if lr in learners)
            if mine:
                out.append(dataclasses.replace(
                    c, learners=mine, executions=args.executions,
                    demos=c.demos if args.demos is None else args.demos,
                    search_steps=args.search_steps))
        return out
    name = "+".join(f"{label}-{getattr(args, n):g}" for n, label in
                    zip(ERROR_OPTIONS, ("mistakes", "rate", "misread"))
                    if getattr(args, n) is not None) + "".join(f"-{a}" for a in confined)
    return [mistakes.Condition(name, mistakes=args.mistakes or 0,
                               mistake_rate=args.mistake_rate or 0.0,
                               misread_rate=args.misread_rate or 0.0,
                               misread_attributes=confined,
                               demos=24 if args.demos is None else args.demos,
                               learners=learners, executions=args.executions,
                               search_steps=args.search_steps)]


def misread_attributes(text: str | None) -> tuple[str, ...]:
    """
    Return the attribute names of ``--misread-attribute`` (comma-separated).

    None gives (): every attribute is misread. Names repeated count once, in their order.
    Raises ValueError, quoting at most 40 characters, for a name that is no attribute.
    """
    if text is None:
        return ()
    names = tuple(dict.fromkeys(n.strip() for n in text.split(",")))
    unknown = [n for n in names if n not in mt.ATTRIBUTES]
    if unknown:
        raise ValueError(f"--misread-attribute: no attribute {unknown[0][:40]!r}; the "
                         f"attributes are {', '.join(mt.ATTRIBUTES)}")
    return names


def _mistakes(args: argparse.Namespace, workers: Workers) -> int:
    """Run the experiments of pbd_sim.experiments.mistakes."""
    learners = _learners(args, mistakes.LEARNERS)
    unknown = [s for s in learners if s not in mistakes.LEARNERS]
    if unknown:
        return _fail(f"unknown learner {', '.join(unknown)}; choose from "
                     f"{', '.join(mistakes.LEARNERS)}")
    if args.mistakes is not None and not 0 <= args.mistakes <= mistakes.WITHIN * 5:
        return _fail(f"--mistakes must be in 0..{mistakes.WITHIN * 5} (5 placements in each "
                     f"of the first {mistakes.WITHIN} demonstrations)")
    for name in ("mistake_rate", "misread_rate"):
        value = getattr(args, name)
        if value is not None and not 0.0 <= value <= 1.0:
            return _fail(f"--{name.replace('_', '-')} must be a probability in [0, 1]")
    for name in ("seeds", "demos", "executions", "search_steps"):
        value = getattr(args, name)
        if value is not None and value < 1:
            return _fail(f"--{name.replace('_', '-')} must be at least 1")
    if args.questions < 0:
        return _fail("--questions cannot be negative")
    try:
        confined = misread_attributes(args.misread_attribute)
    except ValueError as err:
        return _fail(str(err))
    conditions = _conditions(args, learners, confined)
    if not conditions:
        return _fail(f"no condition of the suite runs {', '.join(learners)}")
    args.out = args.out or "results/mistakes"
    options = (["--suite mistakes"] if args.suite else []) + [
        f"--{n.replace('_', '-')} {getattr(args, n):g}" for n in ERROR_OPTIONS
        if getattr(args, n) is not None]
    if confined:
        options.append(f"--misread-attribute {','.join(confined)}")
    if args.search_steps is not None:
        options.append(f"--search-steps {args.search_steps}")
    command = " ".join(["./pbd compare", *options, f"--seeds {args.seeds}",
                        f"--out {shlex.quote(args.out)}"]
                       + ([f"--demos {args.demos}"] if args.demos is not None else [])
                       + [f"--executions {args.executions}", f"--questions {args.questions}",
                          f"--learner {','.join(learners)}",
                          f"--scheduler {args.scheduler}" if workers.scheduler
                          else f"--jobs {workers.processes}"])
    tasks = tuple(mt.TASKS)
    t0 = time.perf_counter()
    runs = mistakes.run_all(conditions, args.seeds, tasks=tasks, questions=args.questions,
                            workers=workers)
    config = {"command": command, "seeds": args.seeds, "tasks": list(tasks),
              "conditions": [dataclasses.asdict(c) | {"describe": c.describe()}
                             for c in conditions],
              "questions": args.questions,
              "jobs": workers.cluster_size if workers.scheduler else workers.processes,
              "wall_seconds": round(time.perf_counter() - t0, 1)}
    if workers.scheduler:
        config["scheduler"] = workers.scheduler
    out = Path(args.out)
    mistakes.write_outputs(runs, conditions, out, config)
    print((out / "mistakes.md").read_text())
    print(f"wrote {out}/mistakes.json, mistakes.md, mistakes.png in {config['wall_seconds']} s")
    if workers.note():
        print(workers.note())
    return 0


def _camera(args: argparse.Namespace, workers: Workers, errors: list[str]) -> int:
    """Run the learners with the camera observer beside the truth (experiments.mistakes.camera)."""
    if args.suite is not None:
        return _fail(f"--observer camera runs its own conditions (clean, one wrong "
                     f"placement); not --suite {args.suite}")
    if args.misread_rate is not None:
        return _fail("--observer camera misreads what perception misreads: no --misread-rate")
    learners = _learners(args, camera.CAMERA_LEARNERS)
    unknown = [s for s in learners if s not in mistakes.STRATEGY_LEARNERS]
    if unknown:
        return _fail(f"unknown learner {', '.join(unknown)} for --observer camera; choose "
                     f"from {', '.join(mistakes.STRATEGY_LEARNERS)}")
    for name in ("seeds", "demos"):
        value = getattr(args, name)
        if value is not None and value < 1:
            return _fail(f"--{name.replace('_', '-')} must be at least 1")
    if args.mistakes is not None and not 0 <= args.mistakes <= mistakes.WITHIN * 5:
        return _fail(f"--mistakes must be in 0..{mistakes.WITHIN * 5}")
    if args.mistake_rate is not None and not 0.0 <= args.mistake_rate <= 1.0:
        return _fail("--mistake-rate must be a probability in [0, 1]")
    if args.questions < 0:
        return _fail("--questions cannot be negative")
    preset = args.camera_noise or "realistic"
    renderer = args.renderer or "auto"
    demos = args.demos or camera.CAMERA_CONDITIONS[0].demos
    conditions = [dataclasses.replace(c, learners=learners, demos=demos)
                  for c in camera.CAMERA_CONDITIONS]
    if errors:
        conditions[1:] = _conditions(args, learners)
        conditions[1] = dataclasses.replace(conditions[1], demos=demos)
    args.out = args.out or "results/perception"
    command = " ".join(["./pbd compare --observer camera", f"--camera-noise {preset}",
                        *[f"--{n.replace('_', '-')} {getattr(args, n):g}" for n in errors],
                        f"--seeds {args.seeds}", f"--demos {demos}",
                        f"--learner {','.join(learners)}", f"--renderer {renderer}",
                        f"--out {shlex.quote(args.out)}",
                        f"--scheduler {args.scheduler}" if workers.scheduler
                        else f"--jobs {workers.processes}"])
    tasks = tuple(mt.TASKS)
    t0 = time.perf_counter()
    results = camera.run_all(conditions, args.seeds, preset, renderer=renderer, tasks=tasks,
                             questions=args.questions, workers=workers)
    config = {"command": command, "camera_noise": preset, "renderer": renderer,
              "seeds": args.seeds, "tasks": list(tasks), "demos": demos,
              "learners": list(learners), "questions": args.questions,
              "jobs": workers.cluster_size if workers.scheduler else workers.processes,
              "wall_seconds": round(time.perf_counter() - t0, 1)}
    out = Path(args.out)
    camera.write_outputs(results, conditions, out, config)
    name = f"compare-camera-{preset}"
    print((out / f"{name}.md").read_text())
    print(f"wrote {out}/{name}.json, {name}.md, {name}.png in {config['wall_seconds']} s")
    if workers.note():
        print(workers.note())
    return 0
