r"""
The fault matrix (issue 14): SIGKILL each node at random moments of a scripted teaching.

For every node in ``--nodes`` x ``--trials-per-node`` moments x ``--strategies``, one trial:

1. ``pbd record`` records every ``/pbd/`` topic into a bag, from before the graph starts;
2. ``pbd launch pbd_sim teach.launch.yaml`` runs the teaching (follow_proposals, so the
   proposer is on the path; use_arm false, so a trial takes seconds; every node respawned
   1 s after it dies, the launch file's default); a ``console`` trial also runs the
   teaching console, from a one-node launch file with the same respawn;
3. at the trial's moment the node's current process (its pid as the launcher printed it)
   gets SIGKILL, once, and respawn brings it back;
4. the instructor runs from a launch file of its own (teach.launch.yaml's instructor entry,
   with its respawn and ``on_exit: shutdown``; the graph's file has the other nodes), so
   when the teaching ends the graph stays up until the recorder has discovered every
   process of the graph started so far (a respawned node is found by the recorder's DDS
   participant only at a later discovery announcement, with Fast DDS after a SIGKILL
   sometimes seconds later: a graph stopped before that would take the newest of what the
   node published out of the bag); then both stop, and the trial passes when all of these
   hold:

   - the run finished and learned: exit code 0 and the instructor's "summary: learned";
   - checked against the bag (:func:`check_bag`): no demonstration lost or counted twice
     (the final model counts exactly the distinct demonstration ids in the bag, and the
     learner's last history lists each of them once), no execution judged twice (two
     different verdicts for one execution id) or left unjudged, and every id unique: a
     scene id, demonstration id, execution id, model revision or proposal id seen with two
     different contents is a failure (the same content again is a redelivery, e.g. a
     latched message republished after a restart, and allowed);
   - the node was killed (a moment after the run ended is reported as "missed", not
     passed; the matrix then runs that trial once more at half the moment, and says so).

Moments are drawn (seeded by ``--seed``) uniformly in 5..90% of the teaching time of a run
with no kill (the instructor's first log line, "teaching task1 ...", to its summary),
measured first for each strategy (that baseline run is also in the table, node "none": it
must pass every check, or the harness itself is wrong). A moment counts from that first
line of the trial's own instructor, so the graph's start-up, whose length varies with the
machine's load, is left out. Per trial the table gives the moment, the outcome, and two
recovery times from the kill: until the launcher respawned the node (``respawn``, about
``respawn_delay``), and until the teaching made progress again (``progress``: the
instructor's next "demonstration"/"correction"/"summary" line; "-" when none came after
the respawn).

    source scripts/env.sh && ROS_DOMAIN_ID=85 python benchmarks/chaos.py \
        --out results/robustness/chaos.md

writes the table and a summary to ``--out`` and a plot next to it (``.png``). Each trial's
launcher output and bag stay in ``--work`` (a temporary folder by default, printed).
Not part of ``make test`` (70 trials take about an hour); tests/graph/test_chaos_small.py
kills each node once with this module's code.
"""
from __future__ import annotations

import argparse
from collections import defaultdict
from dataclasses import dataclass, field, fields, is_dataclass
import math
import os
from pathlib import Path
import random
import re
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
import time

import yaml

from pbd_learner.strategies import available_strategies, ExactStrategy, PaperStrategy

NODES = ("world", "observer", "learner", "executor", "instructor", "proposer", "console")
DEFAULT_STRATEGIES = (ExactStrategy.name, PaperStrategy.name)   # a matrix of ~1 h
REPO = Path(__file__).resolve().parent.parent
PBD = str(REPO / "pbd")
TEACH = REPO / "ros2_ws/install/pbd_sim/share/pbd_sim/launch/teach.launch.yaml"
PROGRESS = re.compile(r"^\[instructor\] (demonstration \d+|correction \d+|summary:)")
# What a kill moment counts from: the launch's start, the instructor's first log line
# (it starts teaching; the graph's start-up time, which varies with the load, is left
# out), or its first judged demonstration (a kill then falls mid-teaching).
ANCHORS = {"launch": None,
           "teaching": re.compile(r"^\[instructor\] .*\bteaching "),
           "first judgment": PROGRESS}
CONSOLE_LAUNCH = """\
launch:
- node:
    pkg: pbd_sim
    exec: console
    name: console
    namespace: pbd
    respawn: "true"
    respawn_delay: "{delay}"
    param:
    - {{from: $(find-pkg-share pbd_sim)/config/pbd.yaml}}
    - {{name: port, value: 0}}
"""


@dataclass(frozen=True)
class Trial:
    """
    One run: kill ``node`` (None: no kill) ``moment`` seconds after ``anchor``.

    ``anchor`` is a key of :data:`ANCHORS`: the matrix counts from "teaching", the small
    test kills at the "first judgment" (mid-teaching whatever the machine's speed).
    """

    strategy: str
    node: str | None
    moment: float = 0.0
    seed: int = 3             # the instructor's scenes (the same in every trial)
    anchor: str = "teaching"


@dataclass
class Outcome:
    """What a trial did and whether it passed (no failures)."""

    trial: Trial
    exit_code: int | None = None
    killed_pid: int | None = None
    kill_time: float | None = None     # monotonic
    respawn_s: float | None = None
    progress_s: float | None = None
    duration_s: float = 0.0
    teaching_s: float | None = None    # the "teaching" anchor -> the instructor's summary
    catch_up_s: float | None = None    # the summary -> the recorder knew every process
    note: str = ""
    demonstrations: int = 0
    executions: int = 0
    failures: list[str] = field(default_factory=list)
    log: Path | None = None

    @property
    def outcome(self) -> str:
        """Give "pass", "missed" (the run ended before the moment) or "FAIL"."""
        if self.failures:
            return "missed" if self.failures == [MISSED] else "FAIL"
        return "pass"


MISSED = "the run ended before the kill moment"


# -- processes --------------------------------------------------------------------------

class Watched:
    """A child process whose output lines are kept with their arrival time (and logged)."""

    def __init__(self, cmd: list[str], log: Path, env: dict):
        self.log_path = log
        self.lines: list[tuple[float, str]] = []
        self._lock = threading.Lock()
        self._file = open(log, "w", encoding="utf-8")
        self.popen = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                      stdin=subprocess.DEVNULL, env=env,
                                      start_new_session=True)
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        for raw in iter(self.popen.stdout.readline, b""):
            line = raw.decode("utf-8", "replace").rstrip("\n")
            with self._lock:
                self.lines.append((time.monotonic(), line))
            self._file.write(line + "\n")
            self._file.flush()
        self.popen.stdout.close()

    def snapshot(self) -> list[tuple[float, str]]:
        with self._lock:
            return list(self.lines)

    def pid_of(self, label: str) -> int | None:
        """Return the current pid of ``label`` as the launcher last reported it."""
        pattern = re.compile(rf"^\[pbd launch\] {re.escape(label)}: "
                             rf"(?:started|respawned) with pid (\d+)")
        found = None
        for _, line in self.snapshot():
            match = pattern.match(line)
            if match:
                found = int(match.group(1))
        return found

    def first_after(self, t: float, pattern: re.Pattern) -> float | None:
        """Return the time of the first line after ``t`` matching ``pattern``."""
        for when, line in self.snapshot():
            if when > t and pattern.search(line):
                return when
        return None

    def wait_for(self, pattern: re.Pattern, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if self.first_after(0.0, pattern) is not None:
                return True
            if self.popen.poll() is not None:
                return self.first_after(0.0, pattern) is not None
            time.sleep(0.05)
        return False

    def stop(self, timeout: float = 30.0) -> int | None:
        """SIGINT (as Ctrl-C), then SIGKILL to its process group after ``timeout``."""
        if self.popen.poll() is None:
            self.popen.send_signal(signal.SIGINT)
            try:
                self.popen.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.popen.pid, signal.SIGKILL)
                self.popen.wait(10)
        self._reader.join(5)
        self._file.close()
        return self.popen.returncode

    def output(self) -> str:
        return "\n".join(line for _, line in self.snapshot())


# -- checks on the bag ------------------------------------------------------------------

def canonical(value):
    """Turn a deserialized message into a hashable value, leaving out every ``header``."""
    if is_dataclass(value):
        return tuple((f.name, canonical(getattr(value, f.name))) for f in fields(value)
                     if f.name != "header")
    if hasattr(value, "tolist"):           # numpy arrays (numeric fields) and scalars
        value = value.tolist()
    if isinstance(value, (list, tuple)):
        return tuple(canonical(v) for v in value)
    if isinstance(value, float) and value != value:
        return "NaN"                       # NaN != NaN, but the same content
    return value


def read_bag(bag: Path) -> dict[str, list]:
    """Return the messages of every topic of ``bag``, in recorded order."""
    from rosbags.highlevel import AnyReader

    topics: dict[str, list] = defaultdict(list)
    with AnyReader([Path(bag)]) as reader:
        for connection, _, raw in reader.messages():
            topics[connection.topic].append(reader.deserialize(raw, connection.msgtype))
    return topics


def _reused(messages, key, what: str) -> list[str]:
    """Name every id of ``messages`` seen with two different contents."""
    contents: dict = defaultdict(set)
    for msg in messages:
        contents[key(msg)].add(canonical(msg))
    return [f"{what} {ident!r} has {len(seen)} different contents"
            for ident, seen in contents.items() if len(seen) > 1]


def check_bag(topics: dict[str, list]) -> tuple[list[str], dict[str, int]]:
    """
    Check a recorded teaching (see the module docstring); return failures and counts.

    ``topics`` is :func:`read_bag`'s result.
    """
    failures: list[str] = []
    demos = topics.get("/pbd/demonstrations", [])
    models = topics.get("/pbd/model", [])
    reports = topics.get("/pbd/executions", [])
    judgments = topics.get("/pbd/judgments", [])
    failures += _reused(topics.get("/pbd/scene", []), lambda m: m.scene_id, "scene id")
    failures += _reused(demos, lambda m: m.demonstration_id, "demonstration id")
    failures += _reused(models, lambda m: (m.strategy, m.revision), "model revision")
    failures += _reused(reports, lambda m: m.execution_id, "execution id")
    failures += _reused(topics.get("/pbd/proposal", []), lambda m: m.scene_id, "proposal id")
    failures += [f"execution {e!r} judged twice, differently" for e in
                 {m.execution_id for m in judgments}
                 if len({canonical(m) for m in judgments if m.execution_id == e}) > 1]
    judged = {m.execution_id for m in judgments}
    executed = {m.execution_id for m in reports}
    failures += [f"execution {e!r} left unjudged" for e in sorted(executed - judged)]
    failures += [f"judgment for {e!r}, an execution never reported" for e in
                 sorted(judged - executed)]
    ids = {m.demonstration_id for m in demos}
    if not models:
        failures.append("no model in the bag")
    else:
        final = max(models, key=lambda m: m.revision)
        if final.demonstrations != len(ids):
            verdict = "lost" if final.demonstrations < len(ids) else "counted twice"
            failures.append(f"the final model (revision {final.revision}) counts "
                            f"{final.demonstrations} demonstrations, the bag has {len(ids)} "
                            f"distinct ids ({verdict})")
    histories = topics.get("/pbd/history", [])
    if histories:
        listed = [r.demonstration_id for r in histories[-1].demonstrations if not r.retracted]
        twice = sorted({d for d in listed if listed.count(d) > 1})
        if twice:
            failures.append(f"the learner's history lists {', '.join(twice)} twice")
        if set(listed) != ids:
            lost = sorted(ids - set(listed))
            extra = sorted(set(listed) - ids)
            failures.append("the learner's last history differs from the bag: "
                            + (f"missing {', '.join(lost)} " if lost else "")
                            + (f"not in the bag {', '.join(extra)}" if extra else ""))
    return failures, {"demonstrations": len(ids), "executions": len(executed)}


# -- one trial --------------------------------------------------------------------------

def trial_env(work: Path) -> dict:
    """Give the children this environment with their own ROS_HOME and log folder."""
    env = dict(os.environ, ROS_HOME=str(work / "ros_home"), ROS_LOG_DIR=str(work / "log"),
               PYTHONUNBUFFERED="1")
    return env


def split_launch_file(work: Path) -> tuple[Path, Path]:
    """
    Write teach.launch.yaml as two launch files in ``work``: the graph, and its instructor.

    Both take every argument of the original. The graph's file has every node but the
    instructor; the instructor's has it alone, with its respawn and its ``on_exit:
    shutdown``, so the instructor's launch ends with the teaching while the graph stays
    up until the bag has caught up with it (see :func:`_wait_for_recorder`).
    """
    tree = yaml.safe_load(TEACH.read_text(encoding="utf-8"))

    def is_instructor(entry) -> bool:
        return "node" in entry and entry["node"].get("exec") == "instructor"

    graph, teacher = work / "graph.launch.yaml", work / "instructor.launch.yaml"
    graph.write_text(yaml.safe_dump(
        {"launch": [e for e in tree["launch"] if not is_instructor(e)]}, sort_keys=False))
    teacher.write_text(yaml.safe_dump(
        {"launch": [e for e in tree["launch"] if "arg" in e or is_instructor(e)]},
        sort_keys=False))
    return graph, teacher


STARTED = re.compile(r"^\[pbd launch\] \S+: (?:started|respawned) with pid (\d+)")
ENDED = re.compile(r"^\[pbd launch\] \S+: process has (?:died|finished cleanly) \[pid (\d+)")
ANNOUNCED = re.compile(r"^\[pbd record\] publisher of /pbd/status: ")
# seconds from "discovered" to "received", see _wait_for_recorder: Fast DDS's default
# heartbeat period, within which a reliable reader hears of every sample it lacks
DRAIN = 3.0
INSTRUCTOR = ": /pbd/instructor"   # its announcements are not the graph's


def recorder_caught_up(starts: list[float], announced: list[float]) -> bool:
    """
    Tell whether the recorder can have discovered every process started at ``starts``.

    ``announced``: when the recorder announced a new publisher of /pbd/status (every
    node has one, so every process is announced once, when discovery first shows it).
    For every start ``t``, at least as many announcements must have come after ``t``
    as processes started from ``t`` on: a process started last and not yet discovered
    leaves one announcement missing.
    """
    starts, announced = sorted(starts), sorted(announced)
    return all(sum(a > t for a in announced) >= len(starts) - i for i, t in enumerate(starts))


def living_starts(lines: list[tuple[float, str]]) -> list[float]:
    """
    Return when each process of a launcher's ``lines`` (time, line) started, if still up.

    A process that has ended (killed, or exited) may have ended before the recorder
    discovered it (a kill 0.6 s after the start): it can never be announced, so it is
    not waited for; what it published before it ended is the bag's to show or lack.
    """
    ended = {m.group(1) for _, line in lines if (m := ENDED.match(line))}
    return [t for t, line in lines
            if (m := STARTED.match(line)) and m.group(1) not in ended]


def _wait_for_recorder(recorder: Watched, launches: list[Watched], timeout: float) -> float | None:
    """
    Wait until the recorder has discovered every process of ``launches``; the seconds waited.

    ``launches`` are those whose processes are still up (the graph's, the console's):
    a process that has ended can no longer be discovered, and its announcements (the
    instructor's, by name) do not count for theirs.

    A process started moments ago (a respawn) is discovered by the recorder's DDS
    participant only at the next discovery announcement of either side, and with
    Fast DDS after a SIGKILL sometimes many seconds later; a graph shut down before that
    takes with it what the process published (its latched topics' history), and the bag
    would lack it. None when ``timeout`` passed first.
    """
    begin = time.monotonic()
    while True:
        starts = [t for launch in launches for t in living_starts(launch.snapshot())]
        announced = [t for t, line in recorder.snapshot()
                     if ANNOUNCED.match(line) and not line.endswith(INSTRUCTOR)]
        if recorder_caught_up(starts, announced):
            # Discovered is not yet received: a new writer's latched history reaches the
            # recorder a round trip after discovery, or at the writer's next heartbeat
            # (3 s) when that first round is lost. One second did not always cover it: a
            # respawned observer's demonstration missed the bag of a run at load 4 on 2
            # cores. (A trial whose bag still lacks something fails, it does not pass.)
            time.sleep(DRAIN)
            return time.monotonic() - begin
        if time.monotonic() - begin > timeout:
            return None
        time.sleep(0.05)


def run_trial(trial: Trial, work: Path, respawn_delay: float = 1.0,
              timeout: float = 600.0) -> Outcome:
    """Run ``trial`` in the folder ``work`` (created) and check it."""
    work.mkdir(parents=True, exist_ok=True)
    env = trial_env(work)
    outcome = Outcome(trial, log=work / "launch.log")
    recorder = Watched([PBD, "record", str(work / "bag")], work / "record.log", env)
    extra: list[Watched] = []
    graph = None
    try:
        # The recorder is up before any node, so no latched or event message is missed.
        if not recorder.wait_for(re.compile(r"recording|waiting|\[pbd record\]"), 60):
            outcome.failures.append("pbd record did not start")
        if trial.node == "console":
            console_file = work / "console.launch.yaml"
            console_file.write_text(CONSOLE_LAUNCH.format(delay=respawn_delay))
            extra.append(Watched([PBD, "launch", str(console_file)], work / "console.log", env))
        graph_file, teacher_file = split_launch_file(work)
        arguments = [f"strategy:={trial.strategy}", f"seed:={trial.seed}",
                     "follow_proposals:=true", "use_arm:=false", "log_level:=warn",
                     f"respawn_delay:={respawn_delay}", f"session:=chaos-{work.name}",
                     f"database:={work / 'learner.sqlite3'}"]
        start = time.monotonic()
        graph = Watched([PBD, "launch", str(graph_file), *arguments], work / "graph.log", env)
        launch = Watched([PBD, "launch", str(teacher_file), *arguments],
                         work / "launch.log", env)
        owner = {"console": extra[0] if extra else None, "instructor": launch}.get(
            trial.node, graph)
        if trial.node is not None:
            _kill_at(trial, outcome, launch, owner, start)
        try:
            outcome.exit_code = launch.popen.wait(max(1.0, timeout - (time.monotonic() - start)))
        except subprocess.TimeoutExpired:
            outcome.failures.append(f"the run did not end within {timeout:.0f} s")
        outcome.duration_s = time.monotonic() - start
        summary = launch.first_after(start, re.compile(r"^\[instructor\] summary:"))
        began = launch.first_after(start, ANCHORS["teaching"])
        if summary is not None and began is not None:
            outcome.teaching_s = summary - began
        # The graph's processes (and the console's) are still up; the instructor's have
        # ended, and what they published is in the bag or gone with them by now.
        outcome.catch_up_s = _wait_for_recorder(recorder, [graph, *extra], 60.0)
        if outcome.catch_up_s is None:
            outcome.failures.append("the recorder did not discover every restarted process "
                                    "within 60 s (the bag may lack what it published)")
        launch.stop()
        graph.stop()
        _recovery(outcome, launch, owner, respawn_delay)
    finally:
        for process in extra + ([graph] if graph is not None else []):
            process.stop()
        recorder.stop()
    out = launch.output()
    if outcome.exit_code != 0 or "[instructor] summary: learned" not in out:
        outcome.failures.append(f"the run did not learn (exit code {outcome.exit_code})")
    try:
        failures, counts = check_bag(read_bag(work / "bag"))
    except Exception as err:  # an unreadable bag is a failed trial, with the reason
        failures, counts = [f"bag unreadable: {err}"], {}
    outcome.failures += failures
    outcome.demonstrations = counts.get("demonstrations", 0)
    outcome.executions = counts.get("executions", 0)
    return outcome


def _kill_at(trial: Trial, outcome: Outcome, launch: Watched, owner: Watched,
             start: float) -> None:
    """Wait for the moment, then SIGKILL the node's current process, once."""
    anchor = ANCHORS[trial.anchor]
    while anchor is not None and launch.popen.poll() is None:
        seen = launch.first_after(0.0, anchor)
        if seen is not None:
            start = seen
            break
        time.sleep(0.02)
    # Until the launcher has said the node's pid (slow under load), the moment waits.
    while time.monotonic() < start + trial.moment or owner.pid_of(trial.node) is None:
        if launch.popen.poll() is not None or owner.popen.poll() is not None:
            break
        time.sleep(0.02)
    pid = owner.pid_of(trial.node)
    if launch.popen.poll() is not None or _shutting_down(launch) or pid is None:
        outcome.failures.append(MISSED if pid is not None else
                                f"no pid of {trial.node} in the launcher's output")
        return
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        # Gone by itself: the run's end took it (MISSED), or it died on its own (a failure).
        outcome.failures.append(MISSED if _shutting_down(launch) else
                                f"{trial.node} (pid {pid}) was already gone at the moment")
        return
    outcome.killed_pid = pid
    outcome.kill_time = time.monotonic()


SHUTTING_DOWN = re.compile(r"^\[pbd launch\] .*shutting down")


def _shutting_down(launch: Watched, before: float = math.inf) -> bool:
    """Tell whether the launcher began its shutdown (the run is ending), before ``before``."""
    began = launch.first_after(0.0, SHUTTING_DOWN)
    return began is not None and began < before


def _recovery(outcome: Outcome, launch: Watched, owner: Watched, respawn_delay: float) -> None:
    """Fill in the respawn and progress times after the kill, from the launchers' lines."""
    if outcome.kill_time is None:
        return
    respawned = owner.first_after(outcome.kill_time, re.compile(
        rf"^\[pbd launch\] {re.escape(outcome.trial.node)}: respawned with pid"))
    if respawned is None:
        if _shutting_down(launch, before=outcome.kill_time + respawn_delay + 1.0):
            # The run was ending (its summary said, or the kill came as it ended): a launch
            # that is shutting down respawns nothing, as ros2 launch does.
            outcome.note = "the launch ended during the respawn delay"
        else:
            outcome.failures.append(f"{outcome.trial.node} was not respawned")
        return
    outcome.respawn_s = respawned - outcome.kill_time
    progressed = launch.first_after(respawned, PROGRESS)
    outcome.progress_s = None if progressed is None else progressed - outcome.kill_time


# -- the matrix -------------------------------------------------------------------------

def plan(nodes, trials_per_node: int, strategies, seed: int,
         durations: dict[str, float]) -> list[Trial]:
    """Draw the trials: each node x ``trials_per_node`` moments x strategy, seeded."""
    rng = random.Random(seed)
    return [Trial(strategy, node, round(rng.uniform(0.05, 0.9) * durations[strategy], 2))
            for strategy in strategies for node in nodes for _ in range(trials_per_node)]


def run_matrix(nodes, trials_per_node: int, strategies, seed: int, work: Path,
               respawn_delay: float = 1.0, progress=None) -> list[Outcome]:
    """Run a baseline (no kill) per strategy, then the planned trials; every outcome."""
    outcomes = []
    say = progress or (lambda outcome: None)
    for strategy in strategies:
        baseline = run_trial(Trial(strategy, None), work / f"{strategy}-none",
                             respawn_delay)
        outcomes.append(baseline)
        say(baseline)
    durations = {o.trial.strategy: o.teaching_s or o.duration_s for o in outcomes}
    trials = plan(nodes, trials_per_node, strategies, seed, durations)
    for k, trial in enumerate(trials):
        outcome = run_trial(trial, work / f"{trial.strategy}-{trial.node}-{k:03d}",
                            respawn_delay)
        if outcome.outcome == "missed":   # a faster run than the baseline: kill earlier
            earlier = Trial(trial.strategy, trial.node, round(trial.moment / 2, 2), trial.seed,
                            trial.anchor)
            outcome = run_trial(earlier, work / f"{trial.strategy}-{trial.node}-{k:03d}-again",
                                respawn_delay)
            outcome.note = f"drawn at {trial.moment:.1f} s, after that run's end: halved"
        outcomes.append(outcome)
        say(outcome)
    return outcomes


# -- report -----------------------------------------------------------------------------

def _seconds(value: float | None) -> str:
    return "-" if value is None else f"{value:.1f}"


def markdown(outcomes: list[Outcome], command: str, plot_name: str | None) -> str:
    """Return the report: the summary per node and strategy, then every trial."""
    lines = ["# Fault matrix: SIGKILL during scripted teaching", "",
             f"`{command}`", "",
             "Each trial runs teach.launch.yaml (follow_proposals, use_arm false, respawn "
             "after 1 s) with a bag recorded throughout, SIGKILLs one node once at the "
             "moment (seconds after the instructor started teaching), and passes when the run "
             "learns (exit 0) and the bag shows no demonstration lost or counted twice, no "
             "execution judged twice or left unjudged, and no id (scene, demonstration, "
             "execution, model revision, proposal) with two contents. respawn: kill -> the "
             "launcher restarted the node; progress: kill -> the instructor's next line; "
             "bag catch-up: the teaching's end -> the recorder had discovered every process "
             "(the graph stays up until then, so the bag holds what a restarted node "
             'published). Node "none": the baseline without a kill (checks the harness).', ""]
    passed = sum(o.outcome == "pass" for o in outcomes)
    lines += [f"**{passed} of {len(outcomes)} trials passed.**", "",
              "| node | strategy | passed | failed | missed | median respawn (s) "
              "| median progress (s) |", "|---|---|---|---|---|---|---|"]
    groups: dict = defaultdict(list)
    for o in outcomes:
        groups[(o.trial.node or "none", o.trial.strategy)].append(o)
    for (node, strategy), group in groups.items():
        def median(values):
            values = [v for v in values if v is not None]
            return statistics.median(values) if values else None
        counts = [sum(o.outcome == kind for o in group) for kind in ("pass", "FAIL", "missed")]
        lines.append(f"| {node} | {strategy} | {counts[0]} | {counts[1]} | {counts[2]} | "
                     f"{_seconds(median(o.respawn_s for o in group))} | "
                     f"{_seconds(median(o.progress_s for o in group))} |")
    if plot_name:
        lines += ["", f"![recovery times]({plot_name})"]
    lines += ["", "## Trials", "",
              "| # | strategy | node | moment (s) | outcome | respawn (s) | progress (s) "
              "| run (s) | bag catch-up (s) | demos | executions | failures |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for k, o in enumerate(outcomes):
        reasons = "; ".join(o.failures).replace("|", "/")
        lines.append(f"| {k} | {o.trial.strategy} | {o.trial.node or 'none'} | "
                     f"{o.trial.moment:.1f} | {o.outcome} | {_seconds(o.respawn_s)} | "
                     f"{_seconds(o.progress_s)} | {o.duration_s:.1f} | "
                     f"{_seconds(o.catch_up_s)} | {o.demonstrations} | "
                     f"{o.executions} | {'; '.join(filter(None, [reasons, o.note]))} |")
    return "\n".join(lines) + "\n"


def plot(outcomes: list[Outcome], path: Path) -> None:
    """Draw each killed node's trials: kill -> progress time, passed (o) or failed (x)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nodes = [n for n in NODES if any(o.trial.node == n for o in outcomes)]
    fig, ax = plt.subplots(figsize=(8, 4))
    for j, strategy in enumerate(sorted({o.trial.strategy for o in outcomes})):
        for i, node in enumerate(nodes):
            for o in outcomes:
                if o.trial.node != node or o.trial.strategy != strategy:
                    continue
                y = o.progress_s if o.progress_s is not None else (o.respawn_s or 0.0)
                ok = o.outcome == "pass"
                ax.scatter(i + (j - 0.5) * 0.25, y, marker="o" if ok else "x",
                           color=f"C{j}", label=f"{strategy} {'pass' if ok else 'fail/missed'}")
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    ax.legend(unique.values(), unique.keys(), fontsize=8)
    ax.set_xticks(range(len(nodes)), nodes)
    ax.set_ylabel("kill -> next teaching progress (s)")
    ax.set_title("SIGKILL during teaching: recovery per node (x: trial failed)")
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].strip())
    parser.add_argument("--nodes", nargs="+", default=list(NODES), choices=NODES)
    parser.add_argument("--trials-per-node", type=int, default=5)
    parser.add_argument("--strategies", nargs="+", default=list(DEFAULT_STRATEGIES),
                        choices=available_strategies())
    parser.add_argument("--seed", type=int, default=14, help="seeds the kill moments")
    parser.add_argument("--respawn-delay", type=float, default=1.0)
    parser.add_argument("--out", type=Path, default=REPO / "results/robustness/chaos.md")
    parser.add_argument("--work", type=Path, default=None,
                        help="folder for each trial's logs and bag (default: a new temporary one)")
    args = parser.parse_args(argv)
    from pbd_sim.progress import bar

    work = args.work or Path(tempfile.mkdtemp(prefix="pbd-chaos-"))
    print(f"trials in {work}", file=sys.stderr)
    total = len(args.strategies) * (1 + len(args.nodes) * args.trials_per_node)
    with bar(total, "chaos", "trial") as shown:
        def progress(outcome: Outcome) -> None:
            shown.update()
            shown.set_postfix_str(f"{outcome.trial.node or 'none'}: {outcome.outcome}")
            if outcome.failures:
                print(f"{outcome.trial.strategy} {outcome.trial.node or 'none'} at "
                      f"{outcome.trial.moment:.1f} s: {outcome.outcome}: "
                      f"{'; '.join(outcome.failures)} (log {outcome.log})", file=sys.stderr)
        outcomes = run_matrix(args.nodes, args.trials_per_node, args.strategies, args.seed,
                              work, args.respawn_delay, progress)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    png = args.out.with_suffix(".png")
    plot(outcomes, png)
    command = "python benchmarks/chaos.py " + " ".join(argv if argv is not None else sys.argv[1:])
    args.out.write_text(markdown(outcomes, command.strip(), png.name), encoding="utf-8")
    print(f"wrote {args.out} and {png}", file=sys.stderr)
    return 0 if all(o.outcome == "pass" for o in outcomes) else 1


if __name__ == "__main__":
    sys.exit(main())
