"""
A teaching run recorded with its camera, read by an independent reader, and perceived again.

``make demo ARGS="strategy:=exact perception:=true"`` (the README's example: the graph
with the perception node) runs while ``pbd record --images`` records it. Then:

- the rosbags library decodes the bag's Image and CameraInfo messages with its own
  built-in definitions of sensor_msgs (not ours, not the bag's embedded ones), and they
  hold what the camera published;
- the no-oracle test: with the graph gone (no world, no scene, no placements), a fresh
  perception node reads the bag's camera topics alone, played by ``pbd play``, and
  publishes the detections the live node published, frame by frame (the same stamps,
  ids, kinds, boxes, positions and scores) for every frame it reads: the newest and at
  least 10 (all of them unless the machine is too loaded for it to keep up). A node
  that also needed the scene would publish nothing here;
  tests/pbd_sim/test_perception_reads_only_pixels.py shows that its source check catches
  such a node.
"""
from __future__ import annotations

import signal
import subprocess

import numpy as np
import pytest

from conftest import node_command, REPO

EXAMPLE = "strategy:=exact perception:=true"
CAMERA = ("/pbd/camera/image_raw", "/pbd/camera/depth", "/pbd/camera/camera_info",
          "/pbd/camera/mount")


@pytest.fixture(scope="module")
def demo_bag(module_spawn, tmp_path_factory, pbd_exe):
    folder = tmp_path_factory.mktemp("camera-bag")
    bag = folder / "teaching"
    recorder = module_spawn([pbd_exe, "record", "--images", "-o", str(bag)])
    recorder.wait_for_output("topics the graph declares, before their publishers appear")
    demo = module_spawn(["make", "--no-print-directory", "demo",
                         f"ARGS={EXAMPLE} database:={folder / 'demos.sqlite3'}"], cwd=REPO)
    assert demo.wait(900) == 0, demo.output()
    assert "[instructor] summary: learned task1" in demo.output()
    recorder.send_signal(signal.SIGINT)
    assert recorder.wait(120) == 0, recorder.output()
    return bag


def stamp_of(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


def bag_messages(bag, topics) -> dict[str, list]:
    """Every message of ``topics``, decoded with rosbags' own Jazzy types (pbd_msgs: the bag's)."""
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import get_types_from_msg, get_typestore, Stores

    store = get_typestore(Stores.ROS2_JAZZY)
    found: dict[str, list] = {t: [] for t in topics}
    with Reader(bag) as reader:
        for c in reader.connections:
            if c.msgtype.startswith("pbd_msgs/"):
                store.register(get_types_from_msg(c.msgdef.data, c.msgtype))
        wanted = [c for c in reader.connections if c.topic in topics]
        for connection, _, raw in reader.messages(connections=wanted):
            found[connection.topic].append(store.deserialize_cdr(raw, connection.msgtype))
    return found


def test_an_independent_reader_decodes_the_camera_of_a_demo_run(demo_bag):
    from pbd_sim.camera import NOMINAL_CAMERA

    got = bag_messages(demo_bag, CAMERA[:3])
    images, depths, infos = (got[t] for t in CAMERA[:3])
    assert images and depths and infos, {t: len(v) for t, v in got.items()}
    for img in images:
        assert (img.width, img.height, img.encoding, img.step) == (640, 480, "rgb8", 1920)
        assert len(img.data) == 640 * 480 * 3 and img.header.frame_id == NOMINAL_CAMERA.frame_id
    for depth in depths:
        metres = np.frombuffer(depth.data.tobytes(), dtype="<f4")
        assert depth.encoding == "32FC1" and metres.size == 640 * 480
        assert np.all(np.isfinite(metres)) and metres.min() > 0
    for info in infos:
        assert np.allclose(np.reshape(info.k, (3, 3)), NOMINAL_CAMERA.K())
        assert info.distortion_model == "plumb_bob" and (info.width, info.height) == (640, 480)
    # every image has its depth and its CameraInfo, stamped alike; only frames after the
    # last whole one may be partial: the recording stopped while they were on their way
    # (each of the three topics is its own reader, and on a loaded machine one can lag
    # another by a frame or two)
    parts = [{stamp_of(m.header) for m in msgs} for msgs in (images, depths, infos)]
    every, whole = set.union(*parts), set.intersection(*parts)
    assert whole and all(k > max(whole) for k in every - whole), sorted(every - whole)


def summary(d) -> tuple:
    """Give what must agree of one Detections: its stamp and every object as read."""
    return (stamp_of(d.header), d.header.frame_id, d.status, tuple(
        (o.id, o.kind, round(o.bbox.center_x, 6), round(o.bbox.center_y, 6),
         round(o.position.x, 6), round(o.position.y, 6), round(o.position.z, 6),
         tuple((a.attribute, tuple((h.class_id, round(h.score, 9)) for h in a.results))
               for a in o.attributes))
        for o in d.detections))


def test_the_perception_node_alone_on_the_bag_gives_the_live_detections(
        demo_bag, spawn, pbd_exe, ros_node):
    from pbd_msgs.msg import Detections

    from pbd_tools import graph
    from pbd_tools.qos import profile

    recorded = bag_messages(demo_bag, ("/pbd/detections", CAMERA[0], CAMERA[1]))
    live = {summary(d)[0]: summary(d) for d in recorded["/pbd/detections"]}
    in_bag = ({stamp_of(m.header) for m in recorded[CAMERA[0]]}
              & {stamp_of(m.header) for m in recorded[CAMERA[1]]})
    expected = {k: v for k, v in live.items() if k in in_bag}
    assert len(expected) >= 10, (len(live), len(in_bag))
    assert all(v[3] for v in expected.values())          # objects were seen
    # nothing of the world is left: no scene, no placements
    assert not ros_node.get_publishers_info_by_topic(graph.SCENE.path)
    assert not ros_node.get_publishers_info_by_topic(graph.PLACEMENTS.path)
    again = []
    ros_node.create_subscription(Detections, graph.DETECTIONS.path,
                                 lambda d: again.append(summary(d)),
                                 profile(graph.DETECTIONS, 1000))
    perception = spawn(node_command("pbd_sim", "perception"))
    perception.wait_for_output("perception ready")
    play = subprocess.run([pbd_exe, "play", str(demo_bag), "--topics", *CAMERA,
                           "--rate", "2", "--wait-for-subscribers", "60"],
                          capture_output=True, text=True, timeout=600)
    assert play.returncode == 0, play.stderr

    newest = max(expected)

    def read_the_newest():
        return newest in {s[0] for s in again}

    # The node may still be working through the played frames (on a loaded machine it
    # can be far behind): wait as long as its detections keep coming, at most 60 s for
    # each next one. It reads the frames in order, skipping the oldest when behind, so
    # the newest frame's detection is the last one to wait for.
    for _ in range(len(in_bag) + 1):
        heard = len(again)
        if read_the_newest() or not ros_node.spin_until(
                lambda: read_the_newest() or len(again) > heard, 60):
            break
    replayed = {s[0]: s for s in again if s[0] in expected}
    # Like a live camera's, its frames are kept last-10 (graph.CAMERA_IMAGE): a node that
    # falls further behind skips the oldest, never the newest; on a quiet machine it reads
    # every one. So: the newest frame, at least 10, and each frame read as it was live.
    assert newest in replayed and len(replayed) >= min(10, len(expected)), (
        len(replayed), len(expected), perception.output()[-3000:])
    # The tracking ids carry over from the frames read before: equal while the node has
    # read the same frames as the live one so far; after a frame skipped by one of them
    # (a loaded machine), every object must still be read alike, under any id.
    read = sorted({s[0] for s in again})
    for key, got in sorted(replayed.items()):
        if [k for k in read if k <= key] == [k for k in sorted(live) if k <= key]:
            assert got == expected[key], key
        else:
            assert without_ids(got) == without_ids(expected[key]), key
    assert perception.stop() == 0, perception.output()


def without_ids(summary_: tuple) -> tuple:
    """Give a :func:`summary` with its objects' tracking ids left out, in a fixed order."""
    return summary_[:3] + (tuple(sorted(o[1:] for o in summary_[3])),)
