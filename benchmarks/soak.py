r"""
The soak (issue 14): many teaching episodes and scene loads in one graph, RSS sampled.

One graph, started once: teach.launch.yaml's world, observer, learner, proposer and
executor (``use_arm:=false``, ``respawn:=false``: a node that dies during the soak stays
dead and is reported, not hidden). Then two phases:

1. ``--episodes`` teaching episodes. An episode is one scripted instructor process (the
   launch file's own instructor command, with seed 1000 + episode, so every episode's
   scene and demonstration ids are new) teaching the task until it is learned. Between
   episodes the learner starts over by *retraction*: every demonstration the learner's
   ``history`` lists as not retracted is taken back (``retract_demonstration``), and the
   soak waits for the model that follows (and for its execution, if the executor runs one)
   before the next instructor starts. This is the simplest start-over that keeps the same
   learner process (a restart would reset its memory and hide a leak); it also means the
   learner's store keeps every retracted demonstration, as retraction is reversible by
   design, so its data grows with the episodes: that growth is the learner's by design.
2. ``--scene-loads`` scene loads: ``reset_scene`` calls to the world, each with a new seed.

A file ``stop`` made in the work folder (``--work``) ends the episodes after the one
running: the report then covers those done, and says so.

A sampler reads ``VmRSS`` from ``/proc/<pid>/status`` of every node's process every
``--interval`` seconds. The report (``--out``, Markdown) gives, per node and phase, the
RSS at the end of the warm-up (the first ``--warmup`` fraction of the phase's items), at
the end, and the growth in between; the target is growth under 10% after warm-up (and,
for the world over the scene loads, under 20 MB). The plot (``--plot``) shows every
node's RSS over the run.

    source scripts/env.sh && ROS_DOMAIN_ID=85 python benchmarks/soak.py \
        --episodes 200 --scene-loads 1000 --out results/robustness/soak.md \
        --plot results/robustness/soak-rss.png

Measured on this project's 2-core machine under load (12 episodes, 300 loads): an episode
(strategy exact, no arm) about 4 s plus ~1 s to start over, a scene load about 0.07 s, so
the full soak takes about 20 minutes (up to ~40 on a busy machine).
"""
from __future__ import annotations

import argparse
from dataclasses import dataclass, field
import os
from pathlib import Path
import re
import statistics
import sys
import tempfile
import threading
import time

from chaos import PBD, REPO, split_launch_file, TEACH, Watched

from pbd_learner.strategies import available_strategies, ExactStrategy

NODES = ("world", "observer", "learner", "proposer", "executor")
DEMONSTRATED = re.compile(r"^demonstration \d+:", re.MULTILINE)   # an instructor's line
TRACE_SITE = Path(__file__).resolve().parent / "memory_trace"


@dataclass
class Sample:
    """One RSS reading of one node."""

    t: float
    phase: str
    item: int          # episodes or scene loads done in that phase
    node: str
    rss_kb: int


@dataclass
class Soak:
    """What the soak saw."""

    samples: list[Sample] = field(default_factory=list)
    episodes: list[tuple[int, float, bool]] = field(default_factory=list)  # (code, s, learned)
    demonstrations: int = 0     # given by the episodes' instructors, in all
    scene_loads: int = 0
    scene_load_failures: int = 0
    notes: list[str] = field(default_factory=list)


SESSION = "soak"   # the graph's and every episode's instructor's


def instructor_command(seed: int, strategy: str) -> list[str]:
    """Return the launch file's instructor command for ``seed``."""
    from pbd_tools.launch_file import parse_launch_file

    # The graph's session: an instructor of another session refuses the graph's models.
    description = parse_launch_file(TEACH, {"seed": str(seed), "strategy": strategy,
                                            "session": SESSION})
    (spec,) = [p for p in description.processes if p.label == "instructor"]
    return list(spec.cmd)


def rss_kb(pid: int) -> int | None:
    """Return VmRSS of ``pid`` in kB, None when the process is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    except (OSError, ValueError):
        return None
    return None


class Sampler(threading.Thread):
    """Samples every node's RSS every ``interval`` seconds into ``soak.samples``."""

    def __init__(self, launch: Watched, soak: Soak, interval: float):
        super().__init__(daemon=True)
        self.launch, self.soak, self.interval = launch, soak, interval
        self.phase, self.item = "start", 0
        self.gone: set[str] = set()
        self.stopped = threading.Event()

    def run(self) -> None:
        while not self.stopped.wait(self.interval):
            self.sample()

    def sample(self) -> None:
        """Read every node's RSS now; note (once) a node whose process is gone."""
        now = time.monotonic()
        for node in NODES:
            pid = self.launch.pid_of(node)
            value = None if pid is None else rss_kb(pid)
            if value is None:
                if node not in self.gone:
                    self.gone.add(node)
                    self.soak.notes.append(f"{node} not running from {self.phase} "
                                           f"item {self.item} on")
                continue
            self.soak.samples.append(Sample(now, self.phase, self.item, node, value))


class Client:
    """The soak's rclpy node: the learner's history and model, retraction, scene loads."""

    def __init__(self):
        import rclpy
        from rclpy.executors import MultiThreadedExecutor

        from pbd_msgs.msg import DemonstrationHistory, ExecutionReport, TaskModel
        from pbd_msgs.srv import ResetScene, RetractDemonstration
        from pbd_tools import graph
        from pbd_tools.protocol import Latest
        from pbd_tools.qos import profile

        rclpy.init()
        self.node = rclpy.create_node("soak", namespace="/" + graph.NAMESPACE)
        self.history, self.model, self.report = Latest(), Latest(), Latest()
        for topic, kind, latest in ((graph.HISTORY, DemonstrationHistory, self.history),
                                    (graph.MODEL, TaskModel, self.model),
                                    (graph.EXECUTIONS, ExecutionReport, self.report)):
            self.node.create_subscription(kind, topic.path, latest.set, profile(topic))
        self.retract = self.node.create_client(RetractDemonstration,
                                               graph.RETRACT_DEMONSTRATION.name)
        self.reset = self.node.create_client(ResetScene, graph.WORLD_RESET.name)
        self.types = RetractDemonstration, ResetScene
        self.executor = MultiThreadedExecutor(2)
        self.executor.add_node(self.node)
        threading.Thread(target=self.executor.spin, daemon=True).start()

    def start_over(self, timeout: float = 60.0) -> str:
        """Retract every demonstration not retracted yet; wait for the model after it."""
        from pbd_tools.protocol import call, ProtocolError

        history = self.history.value
        if history is None:
            return "no history yet"
        ids = [r.demonstration_id for r in history.demonstrations if not r.retracted]
        before = self.model.value.revision if self.model.value is not None else 0
        try:
            for demonstration_id in ids:
                request = self.types[0].Request(demonstration_id=demonstration_id)
                answer = call(self.retract, request, "retract", timeout)
                if not answer.accepted:
                    return f"retraction of {demonstration_id} refused: {answer.message}"
            model = self.model.wait_for(lambda m: m.revision > before, "model", timeout)
            if model.tree and not model.open_question_id:   # the executor will run it
                self.report.wait_for(lambda r: r.model_revision == model.revision,
                                     "execution", timeout)
        except ProtocolError as err:
            return f"start over: {err}"
        return ""

    def load_scene(self, k: int, timeout: float = 60.0) -> bool:
        """Have the world load a scene sampled from a new seed; whether it did."""
        from pbd_tools.protocol import call, ProtocolError

        request = self.types[1].Request(seed=50_000 + k, request_id=f"soak-scene-{k}",
                                        requester="soak")
        try:
            return call(self.reset, request, "reset_scene", timeout).success
        except ProtocolError:
            return False

    def close(self) -> None:
        import rclpy

        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()


def run(episodes: int, scene_loads: int, strategy: str, interval: float, work: Path,
        use_arm: bool = False, trace: str = "", trace_period: float = 30.0) -> Soak:
    """
    Run the soak in ``work`` and return what it saw.

    ``trace`` names a node whose Python allocations are traced (:mod:`memory_trace`):
    its snapshots go to ``work/trace``, every ``trace_period`` seconds.
    """
    from pbd_sim.progress import bar

    soak = Soak()
    env = dict(os.environ, ROS_HOME=str(work / "ros_home"), ROS_LOG_DIR=str(work / "log"),
               PYTHONUNBUFFERED="1")
    graph_env = dict(env)
    if trace:
        graph_env.update(PBD_TRACE_NODE=trace, PBD_TRACE_DIR=str(work / "trace"),
                         PBD_TRACE_PERIOD=str(trace_period),
                         PYTHONPATH=os.pathsep.join([str(TRACE_SITE)]
                                                    + env.get("PYTHONPATH", "").split(os.pathsep)))
    launch = Watched([PBD, "launch", str(split_launch_file(work)[0]),
                      f"strategy:={strategy}", f"use_arm:={str(use_arm).lower()}",
                      "respawn:=false",
                      "log_level:=warn", f"session:={SESSION}",
                      f"database:={work / 'learner.sqlite3'}"], work / "launch.log", graph_env)
    sampler = Sampler(launch, soak, interval)
    client = None
    try:
        for node in NODES:   # every node started, so the sampler knows each one's pid
            if not launch.wait_for(re.compile(rf"^\[pbd launch\] {node}: started with pid"),
                                   60):
                raise RuntimeError(f"{node} did not start:\n{launch.output()}")
        client = Client()
        sampler.start()
        sampler.phase = "episodes"
        with bar(episodes, "episodes", "episode") as shown:
            for k in range(episodes):
                start = time.monotonic()
                # A new person teaching in the same graph: not the last one's progress.
                (work / "ros_home" / "pbd" / "sessions" / SESSION / "instructor.json"
                 ).unlink(missing_ok=True)
                teacher = Watched(instructor_command(1000 + k, strategy),
                                  work / f"instructor-{k:03d}.log", env)
                code = teacher.popen.wait(900)
                teacher.stop()
                learned = code == 0 and "summary: learned" in teacher.output()
                soak.demonstrations += len(DEMONSTRATED.findall(teacher.output()))
                soak.episodes.append((code, time.monotonic() - start, learned))
                if not learned:
                    soak.notes.append(f"episode {k}: exit code {code} (log {teacher.log_path})")
                problem = client.start_over()
                if problem:
                    soak.notes.append(f"episode {k}: {problem}")
                sampler.item = k + 1
                shown.update()
                if (work / "stop").exists():
                    soak.notes.append(f"stopped after {k + 1} of {episodes} episodes "
                                      f"({work / 'stop'} was made)")
                    break
        sampler.sample()
        sampler.phase, sampler.item = "scene loads", 0
        with bar(scene_loads, "scene loads", "load") as shown:
            for k in range(scene_loads):
                soak.scene_loads += 1
                soak.scene_load_failures += not client.load_scene(k)
                sampler.item = k + 1
                shown.update()
        sampler.sample()
    finally:
        sampler.stopped.set()
        if client is not None:
            client.close()
        launch.stop()
    return soak


def growth(soak: Soak, phase: str, node: str, warmup: float):
    """Return (RSS at the end of the warm-up, at the end) in MB, or None without samples."""
    samples = [s for s in soak.samples if s.phase == phase and s.node == node]
    if not samples:
        return None
    last_item = max(s.item for s in samples)
    warm = max(1, round(warmup * last_item)) if last_item else 0
    early = [s.rss_kb for s in samples if s.item == warm] or [samples[0].rss_kb]
    late = [s.rss_kb for s in samples if s.item == last_item]
    return statistics.median(early) / 1024, statistics.median(late) / 1024


def markdown(soak: Soak, warmup: float, command: str, plot_name: str | None) -> str:
    """Return the report: episodes, scene loads, RSS growth per node and phase."""
    learned = sum(e[2] for e in soak.episodes)
    seconds = [e[1] for e in soak.episodes]
    lines = ["# Soak: teaching episodes and scene loads in one graph", "", f"`{command}`", "",
             f"- episodes: {len(soak.episodes)}, learned {learned}"
             + (f", median {statistics.median(seconds):.1f} s each" if seconds else "")
             + f"; {soak.demonstrations} demonstrations in all (each one executed by the "
               f"robot)",
             f"- scene loads: {soak.scene_loads}, failed {soak.scene_load_failures}",
             f"- RSS samples: {len(soak.samples)}; warm-up: the first {warmup:.0%} of each "
             f"phase", "",
             "| phase | node | RSS after warm-up (MB) | RSS at the end (MB) | growth (MB) "
             "| growth | under 10% |", "|---|---|---|---|---|---|---|"]
    for phase in ("episodes", "scene loads"):
        for node in NODES:
            found = growth(soak, phase, node, warmup)
            if found is None:
                continue
            early, late = found
            percent = (late - early) / early * 100 if early else 0.0
            lines.append(f"| {phase} | {node} | {early:.1f} | {late:.1f} | {late - early:+.1f} "
                         f"| {percent:+.1f}% | {'yes' if percent < 10 else 'NO'} |")
    if plot_name:
        lines += ["", f"![RSS over the soak]({plot_name})"]
    if soak.notes:
        lines += ["", "## Notes", ""] + [f"- {note}" for note in soak.notes]
    return "\n".join(lines) + "\n"


def plot(soak: Soak, path: Path) -> None:
    """Draw every node's RSS over time, the phase change marked."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(9, 4.5))
    t0 = min((s.t for s in soak.samples), default=0.0)
    for node in NODES:
        points = [(s.t - t0, s.rss_kb / 1024) for s in soak.samples if s.node == node]
        if points:
            ax.plot(*zip(*points), label=node)
    loads = [s.t - t0 for s in soak.samples if s.phase == "scene loads"]
    if loads:
        ax.axvline(min(loads), color="grey", linestyle="--")
        ax.text(min(loads), ax.get_ylim()[1], " scene loads", va="top", fontsize=8)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("RSS (MB)")
    ax.set_title(f"RSS per node: {len(soak.episodes)} episodes, then {soak.scene_loads} "
                 f"scene loads")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    parser.add_argument("--episodes", type=int, default=200)
    parser.add_argument("--scene-loads", type=int, default=1000)
    parser.add_argument("--strategy", default=ExactStrategy.name,
                        choices=available_strategies())
    parser.add_argument("--interval", type=float, default=1.0, help="seconds between samples")
    parser.add_argument("--warmup", type=float, default=0.1,
                        help="fraction of each phase before growth is measured")
    parser.add_argument("--out", type=Path, default=REPO / "results/robustness/soak.md")
    parser.add_argument("--plot", type=Path, default=REPO / "results/robustness/soak-rss.png")
    parser.add_argument("--work", type=Path, default=None)
    parser.add_argument("--use-arm", action="store_true",
                        help="the executor moves the blocks with the arm (default: by hand)")
    parser.add_argument("--trace", choices=NODES, default="",
                        help="trace this node's Python allocations (tracemalloc snapshots "
                             "in WORK/trace; then: python benchmarks/memory_trace/compare.py)")
    parser.add_argument("--trace-period", type=float, default=30.0,
                        help="seconds between two snapshots of --trace")
    args = parser.parse_args(argv)
    work = args.work or Path(tempfile.mkdtemp(prefix="pbd-soak-"))
    work.mkdir(parents=True, exist_ok=True)
    print(f"soak in {work}", file=sys.stderr)
    soak = run(args.episodes, args.scene_loads, args.strategy, args.interval, work,
               args.use_arm, args.trace, args.trace_period)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    plot(soak, args.plot)
    command = "python benchmarks/soak.py " + " ".join(argv if argv is not None else sys.argv[1:])
    args.out.write_text(markdown(soak, args.warmup, command.strip(),
                                 os.path.relpath(args.plot, args.out.parent)), encoding="utf-8")
    print(f"wrote {args.out} and {args.plot}", file=sys.stderr)
    return 0 if all(e[2] for e in soak.episodes) else 1


if __name__ == "__main__":
    sys.exit(main())
