"""pbd subset: its summary of a TaskModel, and the command against a real latched model."""
from pathlib import Path
import subprocess

from pbd_learner.commands.subset import format_subset
from pbd_msgs.msg import FeatureSubset, Suspect, TaskModel

PEERS = Path(__file__).resolve().parents[1] / "peers"


def run(cmd, timeout=60):
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)


def _model():
    return TaskModel(revision=3, strategy="paper", subset=["object.color", "place.color"],
                     scores=[0.9183, 0.5], train_accuracy=1.0, has_test_accuracy=True,
                     test_accuracy=0.75, demonstrations=3, converged=False,
                     alternatives=[FeatureSubset(features=["object.shape", "place.shape"])])


def test_format_subset_lists_what_the_learner_holds():
    expected = (
        "revision:        3\n"
        "strategy:        paper\n"
        "subset:          object.color (0.918), place.color (0.500)\n"
        "train accuracy:  1.000\n"
        "test accuracy:   0.750 (previous model on the newest demonstration)\n"
        "demonstrations:  3\n"
        "converged:       no\n"
        "alternatives:    1 other subset of the same size fits every demonstration\n"
        "  - object.shape, place.shape\n"
        "suspects:        none\n")
    assert format_subset(_model()) == expected


def test_format_subset_shortens_a_long_list_of_alternatives():
    model = _model()
    model.alternatives = [FeatureSubset(features=[f"object.f{k}", "place.color"])
                          for k in range(12)]
    text = format_subset(model, max_alternatives=10)
    assert "12 other subsets of the same size fit every demonstration" in text
    assert text.count("  - object.f") == 10 and "object.f9," in text and "object.f10," not in text
    assert "... and 2 more (--alternatives 0 lists all)" in text
    assert format_subset(model).count("  - object.f") == 12


def test_format_subset_of_a_first_model():
    text = format_subset(TaskModel(revision=1, subset=["a"], demonstrations=1))
    assert "subset:          a\n" in text  # no scores: names only
    assert "test accuracy:   n/a (first demonstration)" in text
    assert "alternatives:    none" in text


def test_format_subset_lists_the_suspected_placements():
    model = _model()
    model.suspects = [Suspect(demonstration_id="demo-7", block_id="b0", place_id="p2",
                              suggested_place_id="p1", confidence=0.97),
                      Suspect(demonstration_id="demo-9", block_id="b3", place_id="p0",
                              confidence=0.5)]
    text = format_subset(model)
    assert ("suspects:        2 placements believed to be mistakes (pbd demos lists them)\n"
            "  - demo-7: b0 on p2, evidence says p1 (confidence 0.97)\n"
            "  - demo-9: b3 on p0 (confidence 0.50)\n") in text


def test_format_subset_names_the_open_question():
    model = _model()
    assert "open question" not in format_subset(model)
    model.open_question_id = "question-002"
    assert format_subset(model).endswith(
        "open question:   question-002 (the robot acts after the answer: pbd answer)\n")


def test_subset_reads_the_latched_model(spawn, pbd_exe):
    fields = ("{revision: 3, strategy: paper, subset: [object.color, place.color], "
              "scores: [0.9183, 0.5], train_accuracy: 1.0, has_test_accuracy: true, "
              "test_accuracy: 0.75, demonstrations: 3, "
              "alternatives: [{features: [object.shape, place.shape]}]}")
    pub = spawn.python(PEERS / "latched_publisher.py", "/pbd/model", "pbd_msgs/msg/TaskModel",
                       fields)
    pub.wait_for_output("ready")
    out = run([pbd_exe, "subset", "--wait", "30"])
    assert out.returncode == 0, out.stderr
    assert out.stdout == format_subset(_model())


def test_subset_without_model_exits_1(pbd_exe):
    out = run([pbd_exe, "subset", "--wait", "1"])
    assert out.returncode == 1 and "no model on /pbd/model" in out.stderr
