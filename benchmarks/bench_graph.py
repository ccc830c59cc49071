r"""
Benchmark (not a test) of the teaching graph's latency, step by step, against bare DDS.

Starts the world, observer, learner and executor of pbd_sim's teach.launch.yaml (strategy
``exact``, headless pybullet, a fresh learner database) as separate processes with the
``pbd launch`` runner, and demonstrates from its own rclpy node as a person at the shell
does: reset a scene (the world's ``reset_scene``, a given scene), put every block on its
place under task1 by hand (``place_block``, as ``pbd place``), press Finish (the
observer's ``finish``, as ``pbd finish``). For each demonstration it measures, on this
machine's one clock:

- finish:  the Finish call -> the observer's ``Demonstration`` received here;
- learn:   that ``Demonstration`` received -> the learner's ``TaskModel`` for it received;
- execute: that ``TaskModel`` received -> the executor's ``ExecutionReport`` for it received;

once with the executor's arm (``use_arm:=true``) and once without (``use_arm:=false``), and
splits every step by the header stamps the nodes set (observer, learner, the world's scene
and placements, executor).

The baseline runs in the same invocation, between the demonstrations, while the graph is
idle: a second plain rclpy process (``--echo``) republishes whatever it receives, and
the very messages just received (same types, sizes and QoS as the graph's topics) make the
round trip publish -> receive -> republish -> receive; an empty service of the Finish
type gives the round trip of a service call. The ratio of the finish and learn steps is
their median over the median round trip of the message they deliver. The execute step is
several exchanges, not one message, so its baseline is the same exchanges made bare, the
benchmark in the executor's place: a ``reset_scene`` call answered at once with a scene
of the graph's size, one ``place_blocks`` goal with the blocks the execution moved,
answered as the world answers it (with the arm, four feedback phases a block; a ``done``
feedback a block; a result), and half a round trip of the report (it travels once).
Afterwards the learner's own work (``LearningSession`` with its SQLite store and the
message conversions, as the node does it, and ``IncrementalLearner`` alone), the
serialisation of each message, and the world's
scene load, placement by hand and top-view render are timed in this process, on the same
demonstrations and scenes; the learn and execute steps are compared with their floor,
their bare exchanges plus this in-process work.

    source scripts/env.sh && ROS_DOMAIN_ID=46 python benchmarks/bench_graph.py \
        --demonstrations 20 --markdown results/speed/graph.md --plot results/speed/graph.png

Targets (issue 15): Finish -> model under 50 ms at 30 features, model -> report without
the arm under 100 ms, each step at most 3x the bare round trip.
"""
from __future__ import annotations

import argparse
import os
from pathlib import Path
import platform
import sys
import tempfile
import time

import numpy as np

KINDS = ("demonstration", "model", "report")
ECHO_SERVICE = "bench_graph/finish_echo"
ECHO_RESET = "bench_graph/reset_echo"
ECHO_PLACE_BLOCKS = "bench_graph/place_blocks_echo"
STEPS = ("finish", "learn", "execute")
TARGET_FINISH_TO_MODEL_MS = 50.0
TARGET_EXECUTE_NO_ARM_MS = 100.0
TARGET_RATIO = 3.0


def ping_name(kind: str) -> str:
    """Return the topic the benchmark publishes ``kind`` on for the echo."""
    return f"bench_graph/{kind}/ping"


def pong_name(kind: str) -> str:
    """Return the topic the echo republishes ``kind`` on."""
    return f"bench_graph/{kind}/pong"


def message_kinds() -> dict:
    """Return kind -> (message type, the graph topic whose QoS it travels with)."""
    from pbd_msgs.msg import Demonstration, ExecutionReport, TaskModel
    from pbd_tools import graph

    return {"demonstration": (Demonstration, graph.DEMONSTRATIONS),
            "model": (TaskModel, graph.MODEL),
            "report": (ExecutionReport, graph.EXECUTIONS)}


# ------------------------------------------------------------------------ the echo

def echo_node():
    """
    Make the echo node: republish each ping on its pong; answer the services and the action.

    ``reset_scene`` is answered with one scene made at start (the graph's size: task1's
    generator), ``place_blocks`` with the feedback the world sends (phases with the arm,
    ``done`` with an outcome for every block) and a placement a block.
    """
    import numpy as np
    from rclpy.action import ActionServer
    from rclpy.node import Node

    from pbd_msgs.action import PickPlace, PlaceBlocks
    from pbd_msgs.msg import MoveOutcome, Placement
    from pbd_msgs.srv import FinishDemonstration, ResetScene
    from pbd_sim.matching_task import PAPER_TASK, sample_scene
    from pbd_sim.nodes.scene_msgs import scene_to_msg
    from pbd_tools.qos import profile

    phases = (PickPlace.Feedback.PHASE_APPROACH, PickPlace.Feedback.PHASE_GRASP,
              PickPlace.Feedback.PHASE_CARRY, PickPlace.Feedback.PHASE_RELEASE)

    class EchoNode(Node):
        """A plain rclpy node that sends every message back (the bare DDS baseline)."""

        def __init__(self):
            super().__init__("bench_graph_echo")
            for kind, (msg_type, topic) in message_kinds().items():
                pub = self.create_publisher(msg_type, pong_name(kind), profile(topic))
                self.create_subscription(msg_type, ping_name(kind), pub.publish, profile(topic))
            self.create_service(FinishDemonstration, ECHO_SERVICE, self._answer)
            self.scene = scene_to_msg(sample_scene(PAPER_TASK, np.random.default_rng(0)))
            self.create_service(ResetScene, ECHO_RESET, self._reset)
            self.action = ActionServer(self, PlaceBlocks, ECHO_PLACE_BLOCKS, self._place_blocks)

        def _answer(self, request, response):
            response.success, response.message = True, "echo"
            return response

        def _reset(self, request, response):
            response.success, response.scene = True, self.scene
            return response

        def _place_blocks(self, goal_handle):
            goal = goal_handle.request
            outcomes = []
            for index, (block_id, place_id) in enumerate(zip(goal.block_ids, goal.place_ids), 1):
                step = {"index": index, "total": len(goal.block_ids), "block_id": block_id,
                        "place_id": place_id}
                for phase in phases if goal.use_arm else ():
                    goal_handle.publish_feedback(PlaceBlocks.Feedback(**step, phase=phase))
                outcomes.append(MoveOutcome(
                    block_id=block_id, place_id=place_id, success=True, moved=True,
                    placement=Placement(block_id=block_id, place_id=place_id,
                                        placed_by=goal.placed_by, scene_id=self.scene.scene_id)))
                goal_handle.publish_feedback(PlaceBlocks.Feedback(**step, phase="done",
                                                                  outcome=outcomes[-1]))
            goal_handle.succeed()
            return PlaceBlocks.Result(success=True, moves=outcomes)

    return EchoNode()


def run_echo() -> int:
    """Run the echo process until SIGINT."""
    from pbd_tools.spin import spin_node

    return spin_node(echo_node)


# ----------------------------------------------------------------- starting things

def graph_specs(use_arm: bool, database: str, log_level: str, observer: str = "truth") -> list:
    """
    Return the launch file's world, observer, learner and executor, as ``pbd launch`` does.

    With ``observer`` "camera" (the launch argument) also its perception node.
    """
    from pbd_tools.api import find_launch_file
    from pbd_tools.launch_file import parse_launch_file, ProcessSpec

    description = parse_launch_file(
        find_launch_file("pbd_sim", "teach.launch.yaml"),
        {"strategy": "exact", "database": database, "fresh_start": "true",
         "log_level": log_level, "observer": observer})
    specs = []
    for spec in description.processes:
        if spec.label not in ("world", "observer", "learner", "executor", "perception"):
            continue
        if spec.label == "executor":   # use_arm is a node parameter, not a launch argument
            spec = ProcessSpec(spec.label, spec.cmd + ("-p", f"use_arm:={str(use_arm).lower()}"),
                               spec.shutdown_on_exit, spec.output, spec.package, spec.executable)
        specs.append(spec)
    return specs


def echo_spec():
    """Return the echo process (this script with ``--echo``)."""
    from pbd_tools.launch_file import ProcessSpec

    return ProcessSpec("echo", (sys.executable, str(Path(__file__).resolve()), "--echo"))


class Group:
    """A :class:`pbd_tools.process_group.ProcessGroup` with its output in a log file."""

    def __init__(self, specs, log_path: Path):
        from pbd_tools.process_group import ProcessGroup

        self.log = open(log_path, "w")
        # The nodes' sessions and ROS logs go beside the log, not into the user's ~/.ros.
        env = dict(os.environ, ROS_HOME=str(log_path.parent / "ros_home"))
        self.group = ProcessGroup(specs, out=self.log, env=env)

    def __enter__(self):
        self.group.start()
        return self

    def check(self) -> None:
        """Raise if a process of the group has ended."""
        dead = [c.spec.label for c in self.group.children if c.popen.poll() is not None]
        if dead:
            raise RuntimeError(f"{', '.join(dead)} exited; see {self.log.name}")

    def __exit__(self, *exc):
        self.group.shutdown()
        self.log.close()


# --------------------------------------------------------------- the bench's node

def stamp_ns(header) -> int:
    """Return a header's stamp in nanoseconds (the ROS clock is the system clock here)."""
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


class Bench:
    """The benchmark's rclpy node: a person at the shell, with a stopwatch."""

    def __init__(self, timeout: float, images: bool = False):
        import rclpy
        from rclpy.action import ActionClient
        from rclpy.executors import SingleThreadedExecutor

        from pbd_msgs.action import PlaceBlocks
        from pbd_msgs.msg import Placement, Scene as SceneMsg
        from pbd_msgs.srv import FinishDemonstration, PlaceBlock, ResetScene
        from pbd_tools import graph
        from pbd_tools.qos import profile

        self.timeout = timeout
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("bench_graph", context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.seen: dict[str, list] = {k: [] for k in ("demonstration", "model", "report",
                                                      "scene", "placement")}
        self.pongs: dict[str, list] = {k: [] for k in KINDS}
        node = self.node
        topics = dict(message_kinds())
        topics["scene"], topics["placement"] = (SceneMsg, graph.SCENE), (Placement,
                                                                         graph.PLACEMENTS)
        self.readers = {}
        for kind, (msg_type, topic) in topics.items():
            # Deep reader queues: every sample is seen, not only the newest.
            self.readers[kind] = node.create_subscription(
                msg_type, topic.path, self._keeper(self.seen[kind]), profile(topic, 200))
        self.pings = {}
        for kind, (msg_type, topic) in message_kinds().items():
            self.pings[kind] = node.create_publisher(msg_type, ping_name(kind), profile(topic))
            node.create_subscription(msg_type, pong_name(kind), self._keeper(self.pongs[kind]),
                                     profile(topic))
        self.images: list = []
        if images:   # as the teaching console does: the world renders only for a reader
            from sensor_msgs.msg import Image
            node.create_subscription(Image, graph.SCENE_IMAGE.path, self._keeper(self.images),
                                     profile(graph.SCENE_IMAGE))
        self.reset = node.create_client(ResetScene, graph.WORLD_RESET.path)
        self.place = node.create_client(PlaceBlock, graph.WORLD_PLACE.path)
        self.finish = node.create_client(FinishDemonstration, graph.OBSERVER_FINISH.path)
        self.echo_finish = node.create_client(FinishDemonstration, ECHO_SERVICE)
        self.echo_reset = node.create_client(ResetScene, ECHO_RESET)
        self.echo_place_blocks = ActionClient(node, PlaceBlocks, ECHO_PLACE_BLOCKS)
        self.graph = graph

    @staticmethod
    def _keeper(into: list):
        def keep(msg) -> None:
            into.append((time.time_ns(), msg))
        return keep

    def spin_until(self, condition, what, timeout: float | None = None):
        """
        Spin until ``condition()`` is truthy and return it.

        RuntimeError after the timeout, saying ``what`` (a text, or a function giving one).
        """
        end = time.monotonic() + (self.timeout if timeout is None else timeout)
        while True:
            value = condition()
            if value:
                return value
            if time.monotonic() > end:
                what = what() if callable(what) else what
                raise RuntimeError(f"{what}: nothing within {self.timeout:.0f} s")
            self.executor.spin_once(timeout_sec=0.002)

    def call(self, client, request, what: str):
        """Call a service; return (send time ns, answer time ns, response)."""
        self.spin_until(client.service_is_ready, f"{what}: service {client.srv_name}")
        sent = time.time_ns()
        future = client.call_async(request)
        self.spin_until(future.done, what)
        return sent, time.time_ns(), future.result()

    def wait_graph(self) -> None:
        """Wait until the four nodes serve and subscribe what a demonstration needs."""
        g = self.graph
        for client in (self.reset, self.place, self.finish):
            self.spin_until(client.service_is_ready, f"service {client.srv_name}")
        # the learner (two subscriptions) and this node read demonstrations; the executor
        # and this node read the model; the learner publishes it, the executor the report
        self.spin_until(lambda: self.node.count_subscribers(g.DEMONSTRATIONS.path) >= 3
                        and self.node.count_subscribers(g.MODEL.path) >= 2
                        and self.node.count_publishers(g.MODEL.path) >= 1
                        and self.node.count_publishers(g.EXECUTIONS.path) >= 1,
                        "the learner and the executor")
        # events published before their reader matched are lost: wait for every match
        self.spin_until(lambda: all(r.get_publisher_count() >= 1
                                    for r in self.readers.values()),
                        "a publisher for each of " + ", ".join(self.readers))

    def wait_echo(self) -> None:
        """Wait until the echo serves and hears/answers each kind."""
        self.spin_until(self.echo_finish.service_is_ready, "the echo's service")
        self.spin_until(self.echo_reset.service_is_ready, "the echo's reset_scene")
        self.spin_until(self.echo_place_blocks.server_is_ready, "the echo's place_blocks")
        for kind in KINDS:
            self.spin_until(lambda k=kind: self.pings[k].get_subscription_count() >= 1
                            and self.node.count_publishers(pong_name(k)) >= 1,
                            f"the echo of {kind}")

    def first(self, kind: str, test, what: str):
        """Wait for the first message of ``kind`` passing ``test``; return (time ns, msg)."""
        return self.spin_until(lambda: next(((t, m) for t, m in self.seen[kind] if test(m)),
                                            None), what)

    # -------------------------------------------------------------- demonstrating
    def demonstrate(self, scene, rule) -> dict:
        """Demonstrate ``scene`` and follow it to its execution report; the times (ns)."""
        from pbd_msgs.msg import Placement
        from pbd_msgs.srv import FinishDemonstration, PlaceBlock, ResetScene
        from pbd_sim.matching_task import demonstrate
        from pbd_sim.nodes.scene_msgs import scene_to_msg

        sent, answered, reset = self.call(
            self.reset, ResetScene.Request(use_given_scene=True, scene=scene_to_msg(scene)),
            "reset the scene")
        if not reset.success:
            raise RuntimeError(f"reset refused: {reset.message}")
        t = {"reset_call": answered - sent}
        loaded = stamp_ns(reset.scene.header)
        moves = demonstrate(scene, rule)
        for block_id, place_id in moves.items():
            _, _, done = self.call(self.place, PlaceBlock.Request(
                block_id=block_id, place_id=place_id, placed_by=Placement.PLACED_BY_INSTRUCTOR,
                use_arm=False), f"place {block_id}")
            if not done.success:
                raise RuntimeError(f"placing {block_id} on {place_id} failed: {done.message}")

        # The observer reads the same placement events; finish once they have come here.
        def placed() -> set:
            return {m.block_id for _, m in self.seen["placement"]
                    if m.scene_id == scene.scene_id and stamp_ns(m.header) > loaded
                    and m.placed_by == Placement.PLACED_BY_INSTRUCTOR}

        self.spin_until(lambda: placed() >= set(moves),
                        lambda: f"the placement events of {scene.scene_id} (seen: "
                                f"{sorted(placed())}, wanted {sorted(moves)})")
        t["finish_retries"] = 0
        pressed = None
        while True:
            # Named scene and counted placements, as the instructor sends them: an observer
            # that has not heard of them all yet (or, the camera observer, has no frame of
            # the last placement yet) answers busy, and the finish is retried.
            t0, _, finished = self.call(self.finish, FinishDemonstration.Request(
                instructor="bench", scene_id=scene.scene_id, placements=len(moves)),
                "finish the demonstration")
            pressed = t0 if pressed is None else pressed
            if finished.success:
                break
            if not finished.busy or t["finish_retries"] >= 1000:
                raise RuntimeError(f"finish refused: {finished.message}")
            t["finish_retries"] += 1
            time.sleep(0.02)
        demo_id = finished.demonstration_id
        rx_demo, demo = self.first("demonstration", lambda m: m.demonstration_id == demo_id,
                                   f"demonstration {demo_id}")
        rx_model, model = self.first("model", lambda m: m.last_demonstration_id == demo_id
                                     and not m.open_question_id, f"model after {demo_id}")
        t.update(finish=rx_demo - t0, learn=rx_model - rx_demo,
                 pressed_to_model=rx_model - pressed,
                 call_to_observer=stamp_ns(demo.header) - t0,
                 observer_to_rx=rx_demo - stamp_ns(demo.header),
                 observer_to_learner=stamp_ns(model.header) - stamp_ns(demo.header),
                 learner_to_rx=rx_model - stamp_ns(model.header))
        t["messages"] = {"demonstration": demo, "model": model}
        if not model.tree:   # the executor executes only a model with a tree
            return t
        rx_report, report = self.first("report", lambda m: m.model_revision == model.revision,
                                       f"execution of model {model.revision}")
        _, refreshed = self.first("scene", lambda m: m.scene_id == report.scene_id,
                                  f"scene {report.scene_id}")
        moved = sorted(stamp_ns(m.header) for _, m in self.seen["placement"]
                       if m.scene_id == report.scene_id
                       and m.placed_by == Placement.PLACED_BY_ROBOT)
        last = moved[-1] if moved else stamp_ns(refreshed.header)
        t.update(execute=rx_report - rx_model,
                 learner_to_reset=stamp_ns(refreshed.header) - stamp_ns(model.header),
                 reset_to_last_move=last - stamp_ns(refreshed.header),
                 last_move_to_report=stamp_ns(report.header) - last,
                 report_to_rx=rx_report - stamp_ns(report.header))
        t["moves"] = len(moved)
        if moved:
            t["per_move"] = t["reset_to_last_move"] // len(moved)
        t["messages"]["report"] = report
        return t

    # ------------------------------------------------------------------- baseline
    def round_trip(self, kind: str, msg, tag: str) -> int:
        """Send ``msg`` through the echo and back; the round trip in ns."""
        saved = msg.header.frame_id
        msg.header.frame_id = tag
        sent = time.time_ns()
        self.pings[kind].publish(msg)
        back = self.spin_until(lambda: next((t for t, m in self.pongs[kind]
                                             if m.header.frame_id == tag), None),
                               f"the echo of {kind} {tag}")
        msg.header.frame_id = saved
        self.pongs[kind].clear()
        return back - sent

    def service_round_trip(self) -> int:
        """Call the echo's Finish-type service once; the round trip in ns."""
        from pbd_msgs.srv import FinishDemonstration

        sent, answered, _ = self.call(self.echo_finish,
                                      FinishDemonstration.Request(instructor="bench"),
                                      "the echo's service")
        return answered - sent

    def execution_exchanges(self, moves: list[tuple[str, str]], use_arm: bool,
                            report_rt: int) -> int:
        """
        Make the execute step's exchanges with the echo; their time in ns.

        One ``reset_scene`` call, one ``place_blocks`` goal with ``moves`` (sent, accepted,
        the world's feedback for ``use_arm``, result), and half of ``report_rt``, the
        report's round trip.
        """
        from pbd_msgs.action import PlaceBlocks
        from pbd_msgs.msg import Placement
        from pbd_msgs.srv import ResetScene

        t0 = time.time_ns()
        self.call(self.echo_reset, ResetScene.Request(seed=1, requester="executor"),
                  "the echo's reset_scene")
        if moves:
            sent = self.echo_place_blocks.send_goal_async(
                PlaceBlocks.Goal(block_ids=[b for b, _ in moves], place_ids=[q for _, q in moves],
                                 placed_by=Placement.PLACED_BY_ROBOT, use_arm=use_arm),
                feedback_callback=lambda _: None)
            self.spin_until(sent.done, "the echo's place_blocks goal")
            result = sent.result().get_result_async()
            self.spin_until(result.done, "the echo's place_blocks result")
        return time.time_ns() - t0 + report_rt // 2

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


# ------------------------------------------------------------------ in-process parts

def serialisation_ms(msg) -> tuple[int, float, float]:
    """Return (bytes, serialise ms, deserialise ms) of ``msg``, medians of 20."""
    from rclpy.serialization import deserialize_message, serialize_message

    ser, de = [], []
    for _ in range(20):
        t = time.perf_counter()
        data = serialize_message(msg)
        ser.append(time.perf_counter() - t)
        t = time.perf_counter()
        deserialize_message(data, type(msg))
        de.append(time.perf_counter() - t)
    return len(data), 1e3 * float(np.median(ser)), 1e3 * float(np.median(de))


def learner_in_process(demos, repeat: int = 3) -> dict[str, list[float]]:
    """
    Time the learner's work on ``demos`` (Demonstration messages) as the node does it.

    Per demonstration, medians of ``repeat`` replays, in ms: the session's update with its
    SQLite file store (``session``), the same with an in-memory store (``memory``), the
    file store's write alone (``store``), the message conversions (``convert``: arrays in;
    model and history out) and ``IncrementalLearner`` alone (``learner``).
    """
    from pbd_learner.demonstration_store import DemonstrationStore
    from pbd_learner.nodes.conversions import (demonstration_arrays, demonstration_placements,
                                               history_to_msg, update_to_msg)
    from pbd_learner.questions import QuestionPolicy
    from pbd_learner.refinement import IncrementalLearner
    from pbd_learner.learning_session import LearningSession

    keys = ("session", "memory", "store", "convert", "learner")
    runs: dict[str, list] = {k: [] for k in keys}
    for _ in range(repeat):
        with tempfile.TemporaryDirectory() as folder:
            stores = [DemonstrationStore(str(Path(folder) / f"{name}.sqlite3"))
                      for name in ("learner", "alone")] + [DemonstrationStore(":memory:")]
            session = LearningSession(stores[0], "exact", QuestionPolicy())
            in_memory = LearningSession(stores[2], "exact", QuestionPolicy())
            alone = IncrementalLearner("exact")
            run: dict[str, list] = {k: [] for k in keys}
            for n, msg in enumerate(demos, 1):
                t = time.perf_counter()
                names, rows, labels = demonstration_arrays(msg)
                blocks, places = demonstration_placements(msg)
                kw = {"blocks": blocks, "places": places}
                t1 = time.perf_counter()
                update = session.add_demonstration(msg.demonstration_id, names, rows, labels,
                                                   instructor=msg.instructor,
                                                   scene_id=msg.scene_id, **kw)
                t2 = time.perf_counter()
                update_to_msg(update, strategy="exact", revision=n,
                              last_demonstration_id=msg.demonstration_id)
                history_to_msg(session.history())
                t3 = time.perf_counter()
                alone.add_demonstration(names, rows, labels,
                                        demonstration_id=msg.demonstration_id, **kw)
                t4 = time.perf_counter()
                stores[1].add(msg.demonstration_id, names, rows, labels, **kw)
                t5 = time.perf_counter()
                in_memory.add_demonstration(msg.demonstration_id, names, rows, labels, **kw)
                t6 = time.perf_counter()
                for key, dt in (("session", t2 - t1), ("convert", (t1 - t) + (t3 - t2)),
                                ("learner", t4 - t3), ("store", t5 - t4), ("memory", t6 - t5)):
                    run[key].append(1e3 * dt)
            for store in stores:
                store.close()
        for k in keys:
            runs[k].append(run[k])
    return {k: list(np.median(np.array(v), axis=0)) for k, v in runs.items()}


def world_in_process(scenes, rule, arm_scenes: int = 5) -> dict[str, list[float]]:
    """
    Time the world's work in this process, in ms.

    Per scene: loading it, each placement by hand, a 640x400 top render; for the first
    ``arm_scenes`` scenes also each placement with the arm.
    """
    from pbd_sim.matching_task import demonstrate
    from pbd_sim.world import TabletopWorld

    out = {"load": [], "place": [], "render": [], "arm": []}
    with TabletopWorld() as world:
        for n, scene in enumerate(scenes):
            moves = demonstrate(scene, rule)
            t = time.perf_counter()
            world.load_scene(scene)
            out["load"].append(1e3 * (time.perf_counter() - t))
            for block_id, place_id in moves.items():
                t = time.perf_counter()
                world.place_block(block_id, place_id, "instructor", use_arm=False)
                out["place"].append(1e3 * (time.perf_counter() - t))
            t = time.perf_counter()
            world.render("top", 640, 400)
            out["render"].append(1e3 * (time.perf_counter() - t))
            if n < arm_scenes:
                world.load_scene(scene)
                for block_id, place_id in moves.items():
                    t = time.perf_counter()
                    world.place_block(block_id, place_id, "robot", use_arm=True)
                    out["arm"].append(1e3 * (time.perf_counter() - t))
    return out


# -------------------------------------------------------------------------- the run

def percentiles(values) -> tuple[float, float]:
    """Return (median, 90th percentile) of ``values`` (NaN for none)."""
    if not len(values):
        return float("nan"), float("nan")
    return float(np.median(values)), float(np.percentile(values, 90))


def ms(values_ns) -> list[float]:
    return [v / 1e6 for v in values_ns]


def run_config(bench: Bench, use_arm: bool, scenes, rule, args, folder: Path, progress,
               loads: list, observer: str = "truth") -> list[dict]:
    """Start the graph with or without the arm, demonstrate every scene; the records."""
    label = ("with arm" if use_arm else "without arm") + f", {observer} observer"
    tag = f"{'arm' if use_arm else 'hand'}-{observer}"
    specs = graph_specs(use_arm, str(folder / f"learner-{tag}.sqlite3"), args.log_level,
                        observer)
    records = []
    with Group(specs, folder / f"graph-{tag}.log") as group:
        bench.wait_graph()
        # This node's view of the graph can be complete before every writer has matched
        # every reader; a sample sent before then waits for a resend (0.2-1 s seen).
        time.sleep(args.settle)
        for n, scene in enumerate(scenes, 1):
            group.check()
            record = bench.demonstrate(scene, rule)
            record["rt"] = {k: [] for k in (*KINDS, "service", "execution")}
            report = record["messages"].get("report")
            moves = [(p.block_id, p.place_id) for p in report.placements
                     if p.moved] if report is not None else []
            for i in range(args.round_trips):
                for kind, msg in record["messages"].items():
                    record["rt"][kind].append(bench.round_trip(kind, msg, f"rt-{n}-{i}"))
                record["rt"]["service"].append(bench.service_round_trip())
                if report is not None:
                    record["rt"]["execution"].append(bench.execution_exchanges(
                        moves, use_arm, record["rt"]["report"][-1]))
            loads.append(os.getloadavg()[0])
            records.append(record)
            progress.set_postfix_str(label)
            progress.update()
    return records


def scenes_for(args, tag: str):
    """Return the demonstrations' scenes: the random instructor's, under ids of this run."""
    import dataclasses

    from pbd_sim.instructors import RandomInstructor
    from pbd_sim.matching_task import PAPER_TASK

    instructor = RandomInstructor(PAPER_TASK, np.random.default_rng(args.seed))
    return [dataclasses.replace(instructor.next_scene(), scene_id=f"bench-{tag}-{n:03d}")
            for n in range(1, args.demonstrations + 1)]


def run_each_graph(args, variants, one_graph) -> tuple[dict, list[float]]:
    """
    Run ``one_graph(bench, variant, folder, progress, loads)`` for each variant in turn.

    One echo peer and one progress bar serve every graph; each graph gets a benchmark
    node of its own. Returns the results by variant and the load averages sampled.
    """
    from pbd_sim.progress import bar

    results, loads = {}, []
    with tempfile.TemporaryDirectory(prefix="bench_graph-") as tmp:
        folder = Path(args.logs or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        with Group([echo_spec()], folder / "echo.log"), \
                bar(len(variants) * args.demonstrations, "demonstrations",
                    unit="demo") as progress:
            for variant in variants:
                # A node of its own for each graph: with one node for both, its placements
                # reader lost events of the second graph's world at its second or third
                # demonstration, every time (reader depth 50, 200 or 1000; with or
                # without --settle). Not understood; see results/speed/graph.md.
                bench = Bench(args.timeout, args.images)
                try:
                    bench.wait_echo()
                    results[variant] = one_graph(bench, variant, folder, progress, loads)
                finally:
                    bench.close()
    return results, loads


def print_and_save(text: str, markdown: str | None) -> None:
    """Print the report, and write it to ``markdown`` too when one is given."""
    print(text)
    if markdown:
        Path(markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(markdown).write_text(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    ap.add_argument("--demonstrations", type=int, default=20)
    ap.add_argument("--arm", choices=("both", "with", "without"), default="both",
                    help="run the executor with the arm, without it, or both (default)")
    ap.add_argument("--round-trips", type=int, default=5,
                    help="bare round trips of each message after each demonstration")
    ap.add_argument("--seed", type=int, default=1, help="seed of the instructor's scenes")
    ap.add_argument("--timeout", type=float, default=120.0,
                    help="bound (s) on each wait for the graph")
    ap.add_argument("--images", action="store_true",
                    help="subscribe to scene_image as the console does (the world then renders "
                         "after every reset and placement)")
    ap.add_argument("--settle", type=float, default=3.0,
                    help="seconds for DDS discovery to settle once the graph is up (default 3)")
    ap.add_argument("--log-level", default="warn", help="the graph nodes' log level")
    ap.add_argument("--markdown", default=None, help="also write the report to this file")
    ap.add_argument("--plot", default=None, help="write a PNG of the per-demonstration steps")
    ap.add_argument("--logs", default=None,
                    help="keep the nodes' output, learner databases and sessions "
                    "(ros_home/) in this folder")
    ap.add_argument("--observers", action="store_true",
                    help="instead: Finish -> model with the truth observer and with the camera "
                         "observer (observer:=camera, perception on), in one run, without the "
                         "arm; --markdown gets that comparison")
    ap.add_argument("--echo", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.echo:
        return run_echo()
    if args.observers:
        return compare_observers(args, argv)
    if args.demonstrations < 1 or args.round_trips < 1 or args.settle < 0:
        ap.error("--demonstrations and --round-trips must be at least 1, --settle not negative")

    from pbd_sim.matching_task import PAPER_TASK

    configs = {"both": (False, True), "with": (True,), "without": (False,)}[args.arm]
    load_before = os.getloadavg()

    def one_graph(bench, use_arm, folder, progress, loads):
        scenes = scenes_for(args, "arm" if use_arm else "hand")
        return run_config(bench, use_arm, scenes, PAPER_TASK, args, folder, progress, loads)

    results, loads = run_each_graph(args, configs, one_graph)
    load_after = os.getloadavg()
    first = results[configs[0]]
    demos = [r["messages"]["demonstration"] for r in first]
    learner = learner_in_process(demos)
    world = world_in_process(scenes_for(args, "world"), PAPER_TASK)
    sizes = {k: serialisation_ms(first[-1]["messages"][k]) for k in KINDS
             if k in first[-1]["messages"]}
    text = report(args, argv, results, learner, world, sizes, load_before, loads, load_after)
    print_and_save(text, args.markdown)
    if args.plot:
        plot(results, args.plot)
    return 0


def compare_observers(args, argv) -> int:
    """
    Finish -> model with each observer, the same scenes, one graph after the other.

    Finish -> model is the first Finish call sent -> the model for it received here: the
    camera observer answers busy until the perception node has read the frame of the last
    placement, and a person waits for that too.
    """
    from pbd_sim.matching_task import PAPER_TASK

    def one_graph(bench, observer, folder, progress, loads):
        scenes = scenes_for(args, f"hand-{observer}")
        return run_config(bench, False, scenes, PAPER_TASK, args, folder, progress, loads,
                          observer)

    results, loads = run_each_graph(args, ("truth", "camera"), one_graph)
    lines = ["# Finish → model: the truth observer and the camera observer", "",
             f"`python benchmarks/bench_graph.py {' '.join(argv or sys.argv[1:])}` on "
             f"{platform.node()} ({os.cpu_count()} cores), {rmw_name()}; the executor "
             f"without the arm; load average {min(loads):.1f} to {max(loads):.1f} over the "
             "run.", "",
             "Finish → model: the first Finish call sent → the learner's TaskModel for that "
             "demonstration received by the benchmark (busy answers retried every 20 ms).", "",
             "| observer | finishes | median ms | p90 ms | busy answers (total) |",
             "| --- | --- | --- | --- | --- |"]
    for observer, records in results.items():
        median, p90 = percentiles(ms([r["pressed_to_model"] for r in records]))
        lines.append(f"| {observer} | {len(records)} | {median:.1f} | {p90:.1f} | "
                     f"{sum(r['finish_retries'] for r in records)} |")
    text = "\n".join(lines) + "\n"
    print_and_save(text, args.markdown)
    return 0


# ----------------------------------------------------------------------- reporting

def rmw_name() -> str:
    """Return the RMW implementation this process uses."""
    from rclpy.utilities import get_rmw_implementation_identifier

    return get_rmw_implementation_identifier()


def report(args, argv, results, learner, world, sizes, load_before, loads, load_after) -> str:
    """Return the Markdown report of a run."""
    rt = {k: ms([v for rs in results.values() for r in rs for v in r["rt"][k]])
          for k in (*KINDS, "service")}
    rt_median = {k: percentiles(v)[0] for k, v in rt.items()}
    # The execution's bare exchanges differ with the arm (its phases): one baseline each.
    execution_rt = {use_arm: ms([v for r in rs for v in r["rt"]["execution"]])
                    for use_arm, rs in results.items()}
    delivered = {"finish": "demonstration", "learn": "model", "execute": "execution"}
    what = {"finish": "Finish call → Demonstration received",
            "learn": "Demonstration received → TaskModel received",
            "execute": "TaskModel received → ExecutionReport received"}
    lines = [
        "# The teaching graph's latency, step by step, against bare DDS",
        "",
        f"{args.demonstrations} demonstrations of task1 (random instructor, seed {args.seed}) "
        "per configuration, strategy `exact` (30 features), world, observer, learner and "
        f"executor as separate processes over DDS (`{rmw_name()}`, headless pybullet), "
        "started from pbd_sim's teach.launch.yaml as `pbd launch` does and driven from the "
        "benchmark's own rclpy node as a person at the shell does (reset, place by hand, "
        "finish). Times are medians and 90th percentiles over the demonstrations, in ms; the "
        "bare round trip is the same message sent to a plain rclpy echo process and back "
        f"({args.round_trips} after each demonstration, same QoS), and the ratio is the "
        "step's median over the median round trip of the message the step delivers; for the "
        "execution, over the same exchanges made bare (the benchmark in the executor's "
        "place, for each configuration: a reset_scene call answered with a scene, one "
        "place_blocks goal with the blocks moved, a done feedback a block (and four phases "
        "a block with the arm) and a result, half the report's round trip). "
        f"Each graph is given {args.settle:g} s after it is up for DDS discovery to settle. "
        + ("The benchmark subscribes to scene_image, as the teaching console does, so the world "
           "renders a picture after every reset and placement." if args.images else
           "Nobody subscribes to scene_image, so the world renders no pictures."),
        "",
        "Command:",
        "",
        "    source scripts/env.sh && ROS_DOMAIN_ID=46 python benchmarks/bench_graph.py "
        + " ".join(argv if argv is not None else sys.argv[1:]),
        "",
        f"Machine: {platform.machine()}, Python {platform.python_version()}, "
        f"{os.cpu_count()} cores shared with other jobs; 1-minute load average "
        f"{load_before[0]:.1f} before, {min(loads):.1f}–{max(loads):.1f} during "
        f"(median {float(np.median(loads)):.1f}) and {load_after[0]:.1f} after the run. "
        "Seconds move with the load; ratios within the run are what counts.",
        "",
        "## Steps",
        "",
        "| executor | step | median | p90 | bare round trip of | its median | ratio |",
        "|---|---|---:|---:|---|---:|---:|",
    ]
    ratios = {}
    for use_arm, records in results.items():
        label = "arm" if use_arm else "no arm"
        for step in STEPS:
            values = ms([r[step] for r in records if step in r])
            med, p90 = percentiles(values)
            kind = delivered[step]
            base = (percentiles(execution_rt[use_arm])[0] if kind == "execution"
                    else rt_median[kind])
            ratio = med / base
            ratios[(use_arm, step)] = ratio
            lines.append(f"| {label} | {what[step]} | {med:.1f} | {p90:.1f} | {kind} | "
                         f"{base:.2f} | x{ratio:.1f} |")
        f2m = ms([r["finish"] + r["learn"] for r in records])
        med, p90 = percentiles(f2m)
        ratios[(use_arm, "finish_to_model")] = med
        lines.append(f"| {label} | Finish call → TaskModel received | {med:.1f} | {p90:.1f} | "
                     f"demonstration + model | "
                     f"{rt_median['demonstration'] + rt_median['model']:.2f} | "
                     f"x{med / (rt_median['demonstration'] + rt_median['model']):.1f} |")
    lines += ["", "## Targets", ""]
    for use_arm in results:
        label = "with the arm" if use_arm else "without the arm"
        f2m = ratios[(use_arm, "finish_to_model")]
        lines.append(f"- {label}: Finish → model median {f2m:.1f} ms, target under "
                     f"{TARGET_FINISH_TO_MODEL_MS:.0f} ms: "
                     f"{'met' if f2m < TARGET_FINISH_TO_MODEL_MS else 'missed'}.")
        if not use_arm:
            med = percentiles(ms([r["execute"] for r in results[use_arm] if "execute" in r]))[0]
            lines.append(f"- without the arm: model → report median {med:.1f} ms, target under "
                         f"{TARGET_EXECUTE_NO_ARM_MS:.0f} ms: "
                         f"{'met' if med < TARGET_EXECUTE_NO_ARM_MS else 'missed'}.")
        worst = max(ratios[(use_arm, s)] for s in STEPS)
        lines.append(f"- {label}: largest step / bare round trip x{worst:.1f}, target at most "
                     f"x{TARGET_RATIO:.0f}: {'met' if worst <= TARGET_RATIO else 'missed'} ("
                     + ", ".join(f"{s} x{ratios[(use_arm, s)]:.1f}" for s in STEPS) + ").")
    lines += work_section(results, rt_median, execution_rt, learner, world)
    lines += [
        "",
        "## The steps split by the nodes' header stamps",
        "",
        "The observer stamps the Demonstration when it has built it, the learner the "
        "TaskModel after its update, the world the refreshed scene after loading it and "
        "each placement after the move, the executor the ExecutionReport when done.",
        "",
        "| executor | part | median | p90 |",
        "|---|---|---:|---:|",
    ]
    parts = (("call_to_observer", "Finish call → observer's stamp (request, building the "
              "demonstration)"),
             ("observer_to_rx", "observer's stamp → Demonstration received (publish, transport, "
              "deserialise)"),
             ("observer_to_learner", "Demonstration stamp → learner's TaskModel stamp (transport "
              "to the learner, its update, SQLite, conversion)"),
             ("learner_to_rx", "learner's stamp → TaskModel received"),
             ("learner_to_reset", "learner's stamp → world's refreshed-scene stamp (model to "
              "the executor, its goal to itself, reset call, scene load)"),
             ("reset_to_last_move", "refreshed scene → last robot placement (plan, 5 moves)"),
             ("per_move", "the same per block moved"),
             ("last_move_to_report", "last placement → executor's report stamp"),
             ("report_to_rx", "report stamp → ExecutionReport received"),
             ("reset_call", "(the benchmark's own reset_scene call, for comparison)"))
    for use_arm, records in results.items():
        label = "arm" if use_arm else "no arm"
        for key, text in parts:
            med, p90 = percentiles(ms([r[key] for r in records if key in r]))
            lines.append(f"| {label} | {text} | {med:.1f} | {p90:.1f} |")
    retries = sum(r["finish_retries"] for rs in results.values() for r in rs)
    lines += [
        "",
        f"Finish calls refused for placements the observer had not read yet (and retried, "
        f"the time counted from the call that succeeded): {retries}.",
        "",
        "## Bare DDS baseline (same run)",
        "",
        "| message | serialised bytes | round trip median | p90 | one way (half) | "
        "serialise (in-process) | deserialise (in-process) |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for kind in KINDS:
        med, p90 = percentiles(rt[kind])
        size, ser, de = sizes.get(kind, (0, float("nan"), float("nan")))
        lines.append(f"| {kind} | {size} | {med:.2f} | {p90:.2f} | {med / 2:.2f} | "
                     f"{ser:.3f} | {de:.3f} |")
    med, p90 = percentiles(rt["service"])
    lines += [f"| FinishDemonstration service call (empty) | – | {med:.2f} | {p90:.2f} | "
              f"{med / 2:.2f} | – | – |"]
    for use_arm, values in execution_rt.items():
        med, p90 = percentiles(values)
        lines.append(f"| execution {'with' if use_arm else 'without'} the arm: reset_scene + "
                     f"one place_blocks goal with the blocks moved + half the report's round "
                     f"trip | – | {med:.2f} | {p90:.2f} | – | – | – |")
    lines.append("")
    lines += [
        "## Our own work, timed in-process on the same demonstrations",
        "",
        "| part | median | p90 | max |",
        "|---|---:|---:|---:|",
    ]
    for key, text in (("session", "learner: LearningSession.add_demonstration (exact, SQLite "
                       "file store, question policy), as the node"),
                      ("memory", "learner: the same with an in-memory store"),
                      ("store", "learner: the SQLite file store's write alone (WAL, "
                                "synchronous=NORMAL)"),
                      ("learner", "learner: IncrementalLearner.add_demonstration alone"),
                      ("convert", "learner: message → arrays, update → TaskModel, history → "
                       "DemonstrationHistory")):
        med, p90 = percentiles(learner[key])
        lines.append(f"| {text} | {med:.2f} | {p90:.2f} | {max(learner[key]):.2f} |")
    for key, text in (("load", "world: load a scene"), ("place", "world: one placement by hand"),
                      ("arm", "world: one placement with the arm (the first 5 scenes)"),
                      ("render", "world: one 640x400 top-view render (only while someone "
                       "subscribes to scene_image)")):
        med, p90 = percentiles(world[key])
        lines.append(f"| {text} | {med:.2f} | {p90:.2f} | {max(world[key]):.2f} |")
    lines += ["", "Per demonstration (ms; the first configuration for the learner):", "",
              "| executor | # | finish | learn | execute | observer's → learner's stamp | "
              "learner's update in-process |",
              "|---|---:|---:|---:|---:|---:|---:|"]
    for use_arm, records in results.items():
        for n, r in enumerate(records, 1):
            ex = f"{r['execute'] / 1e6:.1f}" if "execute" in r else "–"
            lines.append(f"| {'arm' if use_arm else 'no arm'} | {n} | {r['finish'] / 1e6:.1f} | "
                         f"{r['learn'] / 1e6:.1f} | {ex} | "
                         f"{r['observer_to_learner'] / 1e6:.1f} | "
                         f"{learner['session'][n - 1]:.2f} |")
    return "\n".join(lines) + "\n"


def work_section(results, rt_median, execution_rt, learner, world) -> list[str]:
    """Return the report's section on the learn and execute steps against their floor."""
    lines = [
        "",
        "## The steps against bare DDS plus our own work in-process",
        "",
        "The floor of a step is its bare round trip (as above) plus our own work for it timed "
        "in this process (the last tables): for learning, the learner's update and "
        "conversions of each demonstration; for an execution, a scene load and one "
        "placement per block it moved (world.py alone, not the world node's state file). "
        "What the step takes above its floor is the graph's part: waking the nodes, "
        "scheduling them on the cores, and our work running slower in a busy process than "
        "alone.",
        "",
        "| executor | step | median | floor median | above the floor | ratio |",
        "|---|---|---:|---:|---:|---:|",
    ]
    place = {False: float(np.median(world["place"])),
             True: float(np.median(world["arm"])) if world["arm"] else float("nan")}
    load = float(np.median(world["load"]))
    for use_arm, records in results.items():
        label = "arm" if use_arm else "no arm"
        learn = [r["learn"] / 1e6 for r in records]
        # The in-process replay is of the first configuration's demonstrations.
        floor = [rt_median["model"] + learner["session"][n] + learner["convert"][n]
                 for n in range(min(len(records), len(learner["session"])))]
        executed = [r for r in records if "execute" in r]
        execute = [r["execute"] / 1e6 for r in executed]
        bare = percentiles(execution_rt[use_arm])[0]
        execute_floor = [bare + load + r["moves"] * place[use_arm] for r in executed]
        for step, values, floors in (("learn", learn, floor),
                                     ("execute", execute, execute_floor)):
            med, low = percentiles(values)[0], percentiles(floors)[0]
            lines.append(f"| {label} | {step} | {med:.1f} | {low:.1f} | {med - low:.1f} | "
                         f"x{med / low:.1f} |")
    return lines


def plot(results, path: str) -> None:
    """Write a PNG: per demonstration, the three steps stacked, one panel per configuration."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(results), figsize=(6 * len(results), 4), squeeze=False)
    for ax, (use_arm, records) in zip(axes[0], results.items()):
        x = np.arange(1, len(records) + 1)
        bottom = np.zeros(len(records))
        for step in STEPS:
            values = np.array([r.get(step, 0) / 1e6 for r in records])
            ax.bar(x, values, bottom=bottom, label=step)
            bottom += values
        ax.set_title(f"executor {'with' if use_arm else 'without'} the arm")
        ax.set_xlabel("demonstration")
        ax.set_xticks(x[::2] if len(x) > 10 else x)
        ax.set_ylabel("ms")
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    raise SystemExit(main())
