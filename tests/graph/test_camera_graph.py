"""
The world's camera and the perception node, each its own process, over DDS.

One module-scoped graph (a world and a perception node) serves every test here:

- a scene load publishes one frame: rgb8 image, 32FC1 depth and CameraInfo with the same
  stamp (the scene's) and frame_id, the nominal intrinsics; the mount is latched;
  /diagnostics names the renderer;
- the perception node publishes one Detections per frame, stamped like it, finding as
  many blocks and places as the scene has (the test may read the scene; the node may
  not), with the places' tracking ids the same from frame to frame;
- a reader that connects late gets the newest frames (the stream is transient_local, as
  many as it keeps), and ``pbd echo --once`` prints the first of them as one line;
- ``pbd record`` leaves the camera out unless ``--images``; ``pbd bag-info`` shows sizes;
- bad input to the perception node is refused with a WARN, the node stays up and keeps
  its last good calibration. The bad input comes from a volatile publisher, which the
  node's transient_local subscriptions refuse: it is read through the volatile ones the
  node adds when such a publisher shows up.
"""
from __future__ import annotations

import signal
import subprocess

import numpy as np
import pytest

from conftest import node_command
from malformed import StatusWatch

PERCEPTION = "/pbd/perception"


@pytest.fixture(scope="module")
def nodes(module_spawn):
    children = {"world": module_spawn(node_command("pbd_sim", "world", image_width=0)),
                "perception": module_spawn(node_command("pbd_sim", "perception"))}
    children["world"].wait_for_output("tabletop ready")
    children["perception"].wait_for_output("perception ready")
    return children


class Camera:
    """What the test node receives of the camera and the detections, by stamp (ns)."""

    def __init__(self, ros_node):
        from geometry_msgs.msg import TransformStamped
        from pbd_msgs.msg import Detections
        from sensor_msgs.msg import CameraInfo, Image

        from pbd_tools import graph
        from pbd_tools.qos import profile

        self.frames: dict[str, dict[int, object]] = {"image": {}, "depth": {}, "info": {}}
        self.mounts: list = []
        self.detections: list = []
        for part, msg_type, topic in (("image", Image, graph.CAMERA_IMAGE),
                                      ("depth", Image, graph.CAMERA_DEPTH),
                                      ("info", CameraInfo, graph.CAMERA_INFO)):
            ros_node.create_subscription(
                msg_type, topic.path,
                lambda m, part=part: self.frames[part].setdefault(stamp(m.header), m),
                profile(topic, 10))
        ros_node.create_subscription(TransformStamped, graph.CAMERA_MOUNT.path,
                                     self.mounts.append, profile(graph.CAMERA_MOUNT))
        ros_node.create_subscription(Detections, graph.DETECTIONS.path, self.detections.append,
                                     profile(graph.DETECTIONS, 100))

    def whole(self, key: int) -> bool:
        return all(key in self.frames[part] for part in self.frames)

    def read(self, key: int) -> list:
        return [d for d in self.detections if stamp(d.header) == key]


def stamp(header) -> int:
    return header.stamp.sec * 1_000_000_000 + header.stamp.nanosec


@pytest.fixture(scope="module")
def camera(ros_node):
    return Camera(ros_node)


@pytest.fixture(scope="module")
def watch(ros_node):
    return StatusWatch(ros_node, PERCEPTION)


def load(graph_client, seed: int):
    from pbd_msgs.srv import ResetScene

    reset = graph_client.call(ResetScene, "/pbd/world/reset_scene", ResetScene.Request(seed=seed))
    assert reset.success, reset.message
    return reset.scene


@pytest.fixture(scope="module")
def first_scene(nodes, camera, graph_client):
    scene = load(graph_client, 11)
    key = stamp(scene.header)
    assert graph_client.spin_until(lambda: camera.whole(key) and camera.read(key), 60), (
        {p: list(f) for p, f in camera.frames.items()}, nodes["perception"].output()[-2000:])
    return scene


def test_a_scene_load_publishes_one_calibrated_frame_and_the_mount_is_latched(
        first_scene, camera, graph_client):
    from pbd_sim.camera import NOMINAL_CAMERA
    from pbd_sim.nodes.camera_msgs import image_array, mount_matrix
    from pbd_tools.graph import CAMERA_FRAME, TABLE_FRAME

    key = stamp(first_scene.header)
    image, depth, info = (camera.frames[p][key] for p in ("image", "depth", "info"))
    assert {m.header.frame_id for m in (image, depth, info)} == {CAMERA_FRAME}
    assert (image.encoding, image.width, image.height, image.step) == ("rgb8", 640, 480, 1920)
    assert (depth.encoding, depth.step) == ("32FC1", 2560)
    assert np.allclose(np.reshape(info.k, (3, 3)), NOMINAL_CAMERA.K())
    assert np.allclose(np.reshape(info.p, (3, 4)), NOMINAL_CAMERA.P())
    assert info.distortion_model == "plumb_bob" and list(info.d) == [0.0] * 5
    # the table seen from above: depths between the camera's and the floor's
    metres = image_array(depth, "32FC1")
    height = NOMINAL_CAMERA.pose()[2, 3]
    assert 0.5 * height < float(np.median(metres)) < 1.5 * height
    assert image_array(image, "rgb8").std() > 5          # not a blank frame
    assert graph_client.spin_until(lambda: camera.mounts, 30)
    mount = camera.mounts[-1]
    assert (mount.header.frame_id, mount.child_frame_id) == (TABLE_FRAME, CAMERA_FRAME)
    assert np.allclose(mount_matrix(mount), NOMINAL_CAMERA.pose(), atol=1e-9)


def test_diagnostics_name_the_renderer(nodes, ros_node):
    from diagnostic_msgs.msg import DiagnosticArray
    from pbd_tools import graph
    from pbd_tools.qos import profile

    seen = []
    sub = ros_node.create_subscription(DiagnosticArray, graph.DIAGNOSTICS.path,
                                       lambda a: seen.extend(a.status),
                                       profile(graph.DIAGNOSTICS))
    assert ros_node.spin_until(lambda: any(s.name == "/pbd/world" for s in seen), 30)
    world = next(s for s in seen if s.name == "/pbd/world")
    renderer = world.hardware_id.split("camera ")[1].split(" renderer")[0]
    assert renderer in ("egl", "tiny"), world.hardware_id
    assert world.hardware_id.endswith(f"camera {renderer} renderer, realistic noise")
    ros_node.destroy_subscription(sub)


def test_every_frame_is_read_once_stamped_like_it_with_the_places_ids_kept(
        first_scene, camera, graph_client):
    from pbd_msgs.srv import PlaceBlock

    before = camera.read(stamp(first_scene.header))
    assert len(before) == 1
    seen = before[0]
    kinds = [d.kind for d in seen.detections]
    assert (kinds.count("block"), kinds.count("place")) == (len(first_scene.blocks),
                                                            len(first_scene.places))
    assert seen.header.frame_id == "pbd_camera_optical"
    placed = graph_client.call(PlaceBlock, "/pbd/world/place_block", PlaceBlock.Request(
        block_id=first_scene.blocks[0].id, place_id=first_scene.places[0].id,
        placed_by="instructor"))
    assert placed.success, placed.message
    key = stamp(placed.placement.header)
    assert graph_client.spin_until(lambda: camera.read(key), 60)
    after = camera.read(key)
    assert len(after) == 1 and camera.whole(key)

    def places(d):
        return sorted((round(o.position.x, 2), round(o.position.y, 2), o.id)
                      for o in d.detections if o.kind == "place")
    # the places did not move: same positions (to the centimetre), same ids
    assert places(after[0]) == places(seen)
    assert all(len(d.detections) == len(seen.detections) for d in after)


def test_a_late_reader_gets_the_newest_frames_and_echo_prints_one_line(
        first_scene, camera, ros_node, graph_client, pbd_exe):
    from sensor_msgs.msg import Image

    from pbd_tools import graph
    from pbd_tools.qos import profile

    sent = sorted(camera.frames["image"])     # every frame of this module, by stamp
    late: list[int] = []
    sub = ros_node.create_subscription(Image, graph.CAMERA_IMAGE.path,
                                       lambda m: late.append(stamp(m.header)),
                                       profile(graph.CAMERA_IMAGE))
    try:
        # the writer's history, oldest first: the newest frames sent, as many as it keeps
        assert graph_client.spin_until(lambda: late and late[-1] == sent[-1], 60), \
            (late, sent[-3:])
        assert late == sent[-graph.CAMERA_IMAGE.depth:]
    finally:
        ros_node.destroy_subscription(sub)
    echo = subprocess.run([pbd_exe, "echo", "/pbd/camera/image_raw", "--once", "--timeout", "60"],
                          capture_output=True, text=True, timeout=120)
    assert echo.returncode == 0, echo.stderr
    sec, nanosec = divmod(late[0], 1_000_000_000)     # the first of that history
    assert echo.stdout == (f"sensor_msgs/msg/Image 640x480 rgb8, 921600 bytes, stamp "
                           f"{sec}.{nanosec:09d}, frame pbd_camera_optical\n---\n")


def test_record_leaves_the_camera_out_unless_images_and_bag_info_gives_sizes(
        first_scene, camera, graph_client, spawn, pbd_exe, tmp_path):
    plain = spawn([pbd_exe, "record", "-o", str(tmp_path / "plain")])
    images = spawn([pbd_exe, "record", "--images", "-o", str(tmp_path / "images")])
    plain.wait_for_output("recording /pbd/scene [", timeout=60)
    images.wait_for_output("recording /pbd/scene [", timeout=60)
    images.wait_for_output("first message on /pbd/camera/depth", timeout=60)  # the late joiner's
    scene = load(graph_client, 12)
    key = stamp(scene.header)
    assert graph_client.spin_until(lambda: camera.read(key), 60)
    for recorder in (plain, images):
        recorder.send_signal(signal.SIGINT)
        assert recorder.wait(60) == 0, recorder.output()
    info = {name: subprocess.run([pbd_exe, "bag-info", str(tmp_path / name)],
                                 capture_output=True, text=True, timeout=120).stdout
            for name in ("plain", "images")}
    assert "Topic: /pbd/scene |" in info["plain"]
    assert not [t for t in ("image_raw", "depth", "camera_info")
                if f"/pbd/camera/{t} " in info["plain"]], info["plain"]
    assert "Topic: /pbd/camera/mount |" in info["plain"]      # small and latched: kept
    for topic in ("image_raw", "depth", "camera_info"):
        assert f"Topic: /pbd/camera/{topic} | Type: sensor_msgs/msg/" in info["images"]
    line = next(x for x in info["images"].splitlines() if "/pbd/camera/image_raw" in x)
    count = int(line.split("Count: ")[1].split(" |")[0])
    size = line.split("Size: ")[1].split(" |")[0]
    assert count >= 2 and size.endswith("MiB")          # two frames or more: 0.9 MB each
    assert float(size.split()[0]) + 0.05 >= count * 921_600 / 2**20   # printed to 0.1 MiB


def test_bad_input_is_refused_and_the_last_good_calibration_kept(
        first_scene, camera, watch, ros_node, graph_client):
    from pbd_msgs.msg import NodeStatus
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import CameraInfo, Image
    from std_msgs.msg import Header

    from pbd_tools import graph

    # A plain rclpy publisher (volatile, as a bag recorded before the stream was
    # transient_local): the perception node's transient_local subscriptions refuse it, so
    # the node adds volatile ones (qos.subscribe_stream), the only ones here to match it
    # (the test's own readers are transient_local).
    pubs = {part: ros_node.create_publisher(t, topic.path, QoSProfile(depth=10))
            for part, t, topic in (("image", Image, graph.CAMERA_IMAGE),
                                   ("depth", Image, graph.CAMERA_DEPTH),
                                   ("info", CameraInfo, graph.CAMERA_INFO))}
    assert graph_client.spin_until(lambda: all(p.get_subscription_count() >= 1
                                               for p in pubs.values()), 30)
    # The newest frame the node read: every test before this one waited for the detections
    # of the frames it made. A frame stamped after it is read next, whatever this test
    # holds (a CI run took the newest frame held whole, one older: "out of order"). Its
    # image, depth and info readers may lag the detections: it waits for all three.
    newest = max(stamp(d.header) for d in camera.detections)
    assert graph_client.spin_until(lambda: camera.whole(newest), 30), newest
    good = {part: camera.frames[part][newest] for part in ("image", "depth", "info")}

    def copy(msg, key, **change):
        out = type(msg)()
        for field in msg.get_fields_and_field_types():
            setattr(out, field, getattr(msg, field))
        sec, nanosec = divmod(key, 1_000_000_000)
        out.header = Header(frame_id=msg.header.frame_id)
        out.header.stamp.sec, out.header.stamp.nanosec = sec, nanosec
        for name, value in change.items():
            setattr(out, name, value)
        return out

    def refused(part, msg, words):
        start = len(watch.seen)
        pubs[part].publish(msg)
        status = watch.wait(lambda s: words in s.message, after=start)
        assert status.level == NodeStatus.WARN and len(status.message) < 600, status.message

    later = newest + 1_000_000
    refused("image", copy(good["image"], later, encoding="x" * 100_000),
            "is not supported here; send rgb8")
    refused("image", copy(good["image"], later, step=1000),
            "step, width and height disagree with the data")
    refused("depth", copy(good["depth"], later, width=0, height=0, step=0, data=b""),
            "an empty image")
    k = list(good["info"].k)
    k[0] = 0.0
    refused("info", copy(good["info"], later, k=k), "focal")
    refused("image", copy(good["image"], newest - 1), "out of order")
    # still up, still calibrated: a good frame (no CameraInfo of its own) is read
    fine = newest + 2_000_000
    pubs["image"].publish(copy(good["image"], fine))
    pubs["depth"].publish(copy(good["depth"], fine))
    assert graph_client.spin_until(lambda: camera.read(fine), 30), watch.seen[-3:]
    read = camera.read(fine)[0]
    original = camera.read(newest)[0]
    assert [(d.kind, round(d.position.x, 4), round(d.position.y, 4)) for d in read.detections] \
        == [(d.kind, round(d.position.x, 4), round(d.position.y, 4))
            for d in original.detections]
    for pub in pubs.values():
        ros_node.destroy_publisher(pub)
