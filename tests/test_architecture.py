"""
The import rules of docs/architecture.md, enforced on the source tree.

Every module of the four packages is parsed (not imported) and each of its imports is
resolved to a module name; the rules say which layers may import which. A second check
imports the plain-Python layers in a fresh interpreter and looks at ``sys.modules``, so a
third-party import that pulls rclpy in would be caught too.
"""
from __future__ import annotations

import ast
from pathlib import Path
import re
import subprocess
import sys

SRC = Path(__file__).resolve().parents[1] / "ros2_ws" / "src"
PACKAGES = ("pbd_tools", "pbd_learner", "pbd_sim")
ROS = ("rclpy", "rcl_interfaces", "std_msgs", "sensor_msgs", "geometry_msgs", "diagnostic_msgs",
       "pbd_msgs", "action_msgs", "ament_index_python", "rosidl_parser", "rosbags")

# layer: (module prefixes in it, roots it may import besides the standard library and
# the scientific stack). A module belongs to the first layer whose prefix matches.
LAYERS = {
    "graph names": (("pbd_tools.graph",), ()),
    "bounds": (("pbd_tools.bounded",), ()),
    "tools": (("pbd_tools",), ("pbd_tools", "argcomplete") + ROS),
    "learner adapters": (("pbd_learner.nodes", "pbd_learner.commands"),
                         ("pbd_learner", "pbd_tools") + ROS),
    "learning core": (("pbd_learner",), ("pbd_learner", "pbd_tools.bounded")),
    "sim adapters": (("pbd_sim.nodes", "pbd_sim.commands"),
                     ("pbd_sim", "pbd_learner", "pbd_tools") + ROS),
    # the runner alone may hand the jobs to a Dask cluster
    "experiment runner": (("pbd_sim.experiments.runner",),
                          ("pbd_sim", "pbd_learner", "dask", "distributed")),
    # the experiments also run the peers the learners are compared with
    "experiments": (("pbd_sim.experiments",), ("pbd_sim", "pbd_learner", "sklearn",
                                               "cleanlab")),
    # perception reads pixels and a calibration only: no simulator, no world, no ROS
    "perception core": (("pbd_sim.perception",), ("pbd_sim.perception",
                                                  "pbd_sim.matching_task", "pbd_sim.layout",
                                                  "cv2")),
    # the executor's camera side plans from detections and the scene's sensors: no
    # simulator, no world, no ROS (issue 25: no true pose is read during an execution)
    "camera execution core": (("pbd_sim.seen_execution",), (
        "pbd_sim.perception", "pbd_sim.matching_task", "pbd_sim.layout", "pbd_sim.execution")),
    # cv2: the console sends the camera's frames as JPEG (console/images.py says why)
    "sim library": (("pbd_sim",), ("pbd_sim", "pbd_learner", "pybullet", "pybullet_data",
                                   "pybullet_utils", "PIL", "tqdm", "cv2")),
}
# imports any module may use: the standard library and the scientific stack
COMMON = set(sys.stdlib_module_names) | {"numpy", "scipy", "yaml", "matplotlib"}
# the adapter layers may not import these parts of the learning core's own package
ADAPTER_PREFIXES = ("pbd_learner.nodes", "pbd_learner.commands", "pbd_sim.nodes",
                    "pbd_sim.commands")


def modules():
    """Yield (module name, path) of every module of the packages."""
    for package in PACKAGES:
        root = SRC / package / package
        for path in sorted(root.rglob("*.py")):
            rel = path.relative_to(root.parent).with_suffix("")
            parts = list(rel.parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            yield ".".join(parts), path


def imported(module: str, path: Path) -> set[str]:
    """Absolute names of the modules ``path`` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[:len(package.split(".")) - node.level + 1]
                prefix = ".".join(base)
                target = f"{prefix}.{node.module}" if node.module else prefix
            else:
                target = node.module
            names.add(target)
            # "from pkg import module" imports pkg.module when it is one of ours
            names.update(f"{target}.{alias.name}" for alias in node.names
                         if target.split(".")[0] in PACKAGES)
    return names


def layer_of(module: str) -> str:
    for name, (prefixes, _) in LAYERS.items():
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return name
    raise AssertionError(f"{module} belongs to no layer of docs/architecture.md")


ALL = list(modules())


def test_each_module_imports_only_what_its_layer_may():
    assert len(ALL) > 60
    wrong = {}
    for module, path in ALL:
        _, allowed = LAYERS[layer_of(module)]
        bad = sorted(name for name in imported(module, path)
                     if name.split(".")[0] not in COMMON
                     and not any(name == a or name.startswith(a + ".") for a in allowed))
        if bad:
            wrong[f"{module} ({layer_of(module)})"] = bad
    assert not wrong, wrong


def test_the_core_layers_reach_no_adapter():
    """Plain-Python modules never import a node or a command module."""
    for module, path in ALL:
        if layer_of(module) in ("learning core", "sim library", "experiments",
                                "experiment runner", "graph names", "bounds",
                                "perception core"):
            reached = [n for n in imported(module, path) if n.startswith(ADAPTER_PREFIXES)]
            assert not reached, f"{module} imports adapters {reached}"


def test_no_command_imports_another_command():
    commands = [(m, p) for m, p in ALL if ".commands." in m]
    assert len(commands) > 15
    for module, path in commands:
        others = [n for n in imported(module, path)
                  if ".commands." in n and n != module and not n.endswith(".commands")]
        assert not others, f"{module} imports the commands {others}; share code in pbd_tools.api"


def test_the_plain_layers_import_no_ros_at_run_time():
    """Importing every learning-core, sim-library and graph-names module loads no rclpy."""
    plain = [m for m, _ in ALL
             if layer_of(m) in ("learning core", "sim library", "experiments",
                                "experiment runner", "graph names", "bounds",
                                "perception core")]
    code = ("import importlib, sys\n"
            f"for m in {plain!r}: importlib.import_module(m)\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
            f"{ROS!r})\n"
            "assert not bad, bad\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert len(plain) > 30


def node_modules() -> list[str]:
    """Return the module of every node the packages install (their console_scripts)."""
    found = []
    for package in PACKAGES:
        setup = (SRC / package / "setup.py").read_text(encoding="utf-8")
        found += re.findall(r'"\w+ = ([\w.]+_node):main"', setup)
    return found


# Nodes that need scipy for one path only import it on that path: a node's start is the
# bulk of its CPU in a test (and scipy is 0.4-0.5 s of it; the camera mount's quaternion
# is pbd_sim.rotations', the noisy look's blur imports scipy on its first frame).
def test_every_node_starts_without_scipy():
    nodes = node_modules()
    assert {"pbd_sim.nodes.world_node", "pbd_learner.nodes.learner_node",
            "pbd_sim.nodes.perception_node"} <= set(nodes) and len(nodes) >= 8, nodes
    code = ("import importlib, sys\n"
            f"for m in {nodes!r}: importlib.import_module(m)\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] == 'scipy')\n"
            "assert not bad, bad[:10]\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]


# The experiment suites (each a module or a package, with the modules that are its own) and
# the modules every suite may share. A suite runs its jobs through the runner and imports no
# other suite: what two suites need goes to a shared module.
SUITES = {"paper": ("pbd_sim.experiments.paper", "pbd_sim.experiments.report"),
          "beyond": ("pbd_sim.experiments.beyond",),
          "mistakes": ("pbd_sim.experiments.mistakes",)}
SHARED = ("pbd_sim.experiments", "pbd_sim.experiments.runner", "pbd_sim.experiments.recovery",
          "pbd_sim.experiments.camera_rig")
RUNNER = "pbd_sim.experiments.runner"


def suite_of(module: str) -> str | None:
    for suite, prefixes in SUITES.items():
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return suite
    return None


def suite_problems(imports: dict[str, set[str]]) -> list[str]:
    """Return what breaks the suites' rules in ``imports`` (module -> names it imports)."""
    problems = []
    for module, names in sorted(imports.items()):
        mine = suite_of(module)
        if mine is None and module not in SHARED:
            problems.append(f"{module} is neither a suite's module nor a shared one")
        others = sorted(n for n in names if suite_of(n) not in (None, mine))
        if mine and others:
            problems.append(f"{module} (suite {mine}) imports another suite: {others}")
    for suite in SUITES:
        if not any(RUNNER in names for m, names in imports.items() if suite_of(m) == suite):
            problems.append(f"suite {suite} does not run its jobs through {RUNNER}")
    return problems


def experiments_imports() -> dict[str, set[str]]:
    return {m: imported(m, p) for m, p in ALL
            if m == "pbd_sim.experiments" or m.startswith("pbd_sim.experiments.")}


def test_each_suite_uses_the_runner_and_imports_no_other_suite():
    imports = experiments_imports()
    assert {suite_of(m) for m in imports} >= set(SUITES)
    assert not suite_problems(imports)


def test_the_suite_rules_catch_a_suite_that_imports_another():
    """The check above can fail: mistakes importing beyond, or a suite without the runner."""
    imports = experiments_imports()
    crossing = dict(imports)
    crossing["pbd_sim.experiments.mistakes"] = (imports["pbd_sim.experiments.mistakes"]
                                                | {"pbd_sim.experiments.beyond"})
    assert suite_problems(crossing) == [
        "pbd_sim.experiments.mistakes (suite mistakes) imports another suite: "
        "['pbd_sim.experiments.beyond']"]
    alone = {m: names - {RUNNER} if suite_of(m) == "paper" else names
             for m, names in imports.items()}
    assert suite_problems(alone) == [f"suite paper does not run its jobs through {RUNNER}"]


def absolute_graph_names(path: Path) -> list[str]:
    """Return where a module uses an absolute graph name (``graph.X.path`` and kin)."""
    absolute = {"path", "feedback_topic", "status_topic", "cancel_service"}
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [f"{path.name}:{node.lineno} .{node.attr}" for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and node.attr in absolute
            and isinstance(node.value, ast.Attribute)
            and isinstance(node.value.value, ast.Name) and node.value.value.id == "graph"]


def test_nodes_use_relative_graph_names_only():
    # A node in /NAME/pbd (namespace:=NAME) must not reach for /pbd/...: its names are
    # relative (graph.X.name, graph.X.hidden(...)); absolute ones are for the tools.
    nodes = [path for module, path in modules() if module.startswith(("pbd_learner.nodes",
                                                                      "pbd_sim.nodes"))]
    assert nodes
    found = [hit for path in nodes for hit in absolute_graph_names(path)]
    assert not found, found


def test_the_relative_names_rule_catches_an_absolute_name(tmp_path):
    module = tmp_path / "node.py"
    module.write_text("from pbd_tools import graph\nname = graph.MODEL.path\n")
    assert absolute_graph_names(module) == ["node.py:2 .path"]


# What perception must never read (issue 24): the simulator, the world, ROS.
NOT_FOR_PERCEPTION = ("pybullet", "pybullet_data", "pybullet_utils", "pbd_sim.world",
                      "pbd_sim.bodies", "pbd_sim.camera", "rclpy")


def perception_problems(imports: dict[str, set[str]]) -> list[str]:
    """Return the forbidden imports of the perception modules in ``imports``."""
    return [f"{module} imports {name}" for module, names in sorted(imports.items())
            for name in sorted(names)
            if any(name == f or name.startswith(f + ".") for f in NOT_FOR_PERCEPTION)]


def perception_imports() -> dict[str, set[str]]:
    return {m: imported(m, p) for m, p in ALL if layer_of(m) == "perception core"}


def test_perception_imports_no_simulator_no_world_and_no_ros():
    imports = perception_imports()
    assert {"pbd_sim.perception", "pbd_sim.perception.detect"} <= set(imports)
    assert not perception_problems(imports)
    # at run time too: importing it loads none of them (a fresh interpreter)
    code = ("import sys, pbd_sim.perception\n"
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in "
            "('pybullet', 'pybullet_data', 'pybullet_utils', 'rclpy') "
            "or m in ('pbd_sim.world', 'pbd_sim.bodies', 'pbd_sim.camera'))\n"
            "assert not bad, bad\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr


def test_the_perception_rule_catches_a_module_that_reads_the_world(tmp_path):
    """The check above can fail: a perception module importing the world or pybullet."""
    spy = tmp_path / "spy.py"
    spy.write_text("import pybullet\nfrom pbd_sim.world import TabletopWorld\n"
                   "from ..camera import render_frame\n")
    names = imported("pbd_sim.perception.spy", spy)
    imports = {**perception_imports(), "pbd_sim.perception.spy": names}
    assert perception_problems(imports) == [
        "pbd_sim.perception.spy imports pbd_sim.camera",
        "pbd_sim.perception.spy imports pbd_sim.camera.render_frame",
        "pbd_sim.perception.spy imports pbd_sim.world",
        "pbd_sim.perception.spy imports pbd_sim.world.TabletopWorld",
        "pbd_sim.perception.spy imports pybullet"]
    # and the layer rule refuses the same imports
    _, allowed = LAYERS[layer_of("pbd_sim.perception.spy")]
    assert "pybullet" not in allowed and "pbd_sim" not in allowed


def unbounded_action_servers(path: Path) -> list[str]:
    """Return where a module builds an ``ActionServer`` without ``result_timeout=RESULT_KEPT``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return [f"{path.name}:{node.lineno}" for node in ast.walk(tree)
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Name)
            and node.func.id == "ActionServer"
            and not any(k.arg == "result_timeout" and isinstance(k.value, ast.Name)
                        and k.value.id == "RESULT_KEPT" for k in node.keywords)]


def test_every_action_server_keeps_finished_results_a_bounded_time():
    # rclpy keeps a finished goal's result 900 s by default (issue 27: the memory of a
    # long session); every server of the graph keeps it pbd_tools.spin.RESULT_KEPT s.
    servers = [path.name for _, path in modules()
               if "ActionServer(" in path.read_text(encoding="utf-8")]
    assert {"world_node.py", "executor_node.py"} <= set(servers)
    found = [hit for _, path in modules() for hit in unbounded_action_servers(path)]
    assert not found, found


def test_the_result_timeout_rule_catches_a_server_with_rclpy_default(tmp_path):
    module = tmp_path / "node.py"
    module.write_text("a = ActionServer(node, T, 'x', run)\n"
                      "b = ActionServer(node, T, 'y', run, result_timeout=RESULT_KEPT)\n")
    assert unbounded_action_servers(module) == ["node.py:1"]


# The sizes issue 26 set when it split the big modules: a node keeps its ROS 2 plumbing
# only, the console's session its state, and each experiment module one job.
SIZE_LIMITS = {"pbd_sim/pbd_sim/nodes/executor_node.py": 350,
               "pbd_sim/pbd_sim/console/teaching_session.py": 450}
EXPERIMENT_MODULE_LIMIT = 450


def test_the_split_modules_stay_within_their_sizes():
    too_big = {rel: n for rel, limit in SIZE_LIMITS.items()
               if (n := len((SRC / rel).read_text(encoding="utf-8").splitlines())) > limit}
    experiments = sorted((SRC / "pbd_sim" / "pbd_sim" / "experiments").rglob("*.py"))
    assert len(experiments) > 5
    too_big.update({str(p.relative_to(SRC)): n for p in experiments
                    if (n := len(p.read_text(encoding="utf-8").splitlines()))
                    > EXPERIMENT_MODULE_LIMIT})
    assert not too_big, too_big
