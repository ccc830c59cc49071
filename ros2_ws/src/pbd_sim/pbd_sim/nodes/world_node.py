"""
The world node: owns the pybullet tabletop and carries out placements.

Services ``~/reset_scene`` (sample a scene from a seed, under a new id every time:
:mod:`pbd_sim.scene_ids`; or load a given one, which keeps its id) and
``~/place_block`` (move a block onto a place, by hand or with the arm). Publishes the
scene on ``scene`` (latched) and every placement attempt on ``placements``, and a
top-view picture of the table on ``scene_image`` (latched ``sensor_msgs/Image``, rgb8)
after every reset and every placement, stamped like the scene or placement it shows.
Pictures are rendered only while someone subscribes (a render costs about as much as a
placement by hand); a new subscriber is sent the current picture when it connects.

Parameters
----------
task : str, default "task1"
    The matching rule scenes are sampled for (every block gets exactly one matching
    place). The learner never sees it.
gui : bool, default False
    Open the pybullet GUI window instead of running headless.
image_width, image_height : int, default 640, 400
    Size of the ``scene_image`` pictures (0 for either: publish none).

"""
from __future__ import annotations

import sys

from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from pbd_msgs.msg import Placement, Scene as SceneMsg
from pbd_msgs.srv import PlaceBlock, ResetScene
from pbd_tools import graph
from pbd_tools.health import ERROR, Health
from pbd_tools.parameters import declare_parameters, Param
from pbd_tools.qos import profile
from pbd_tools.spin import spin_node

from .scene_msgs import pose_msg, scene_from_msg, scene_to_msg
from ..matching_task import scene_from_seed, TASKS
from ..scene_ids import SceneIds
from ..world import TabletopWorld

PARAMETERS = (
    Param("task", "task1", "matching rule scenes are sampled for", read_only=True,
          choices=tuple(TASKS)),
    Param("gui", False, "open the pybullet GUI", read_only=True),
    Param("image_width", 640, "width of the scene_image pictures (0: none)", read_only=True,
          minimum=0),
    Param("image_height", 400, "height of the scene_image pictures (0: none)", read_only=True,
          minimum=0),
)


class WorldNode(Node):

    def __init__(self, **kwargs):
        super().__init__("world", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        self.rule = TASKS[self.p["task"]]
        self.world = TabletopWorld(gui=self.p["gui"])
        self._last_placement = Placement()
        self.scene_ids = SceneIds()   # a new id for every seeded reset
        self.world.add_listener(self._on_placement)
        self.scene_pub = self.create_publisher(SceneMsg, graph.SCENE.name, profile(graph.SCENE))
        self.placement_pub = self.create_publisher(Placement, graph.PLACEMENTS.name,
                                                   profile(graph.PLACEMENTS))
        self._shown_header: Header | None = None   # what the current picture shows
        self.image_pub = self.create_publisher(
            Image, graph.SCENE_IMAGE.name, profile(graph.SCENE_IMAGE),
            event_callbacks=PublisherEventCallbacks(matched=self._on_image_matched))
        self.create_service(ResetScene, graph.WORLD_RESET.private_name, self._reset)
        self.create_service(PlaceBlock, graph.WORLD_PLACE.private_name, self._place)
        self.health = Health(self, hardware_id="pybullet tabletop")
        self.get_logger().info(f"tabletop ready (scenes for {self.rule.name})")

    def _scene_msg(self) -> SceneMsg:
        scene = self.world.scene
        poses = {b.id: self.world.block_pose(b.id) for b in scene.blocks}
        poses.update({q.id: (self.world.place_center(q.id),) for q in scene.places})
        msg = scene_to_msg(scene, poses)
        msg.header = Header(stamp=self.get_clock().now().to_msg(), frame_id="world")
        return msg

    def _reset(self, request, response):
        try:
            if request.use_given_scene:
                scene = scene_from_msg(request.scene)
            else:
                scene = scene_from_seed(self.rule, int(request.seed),
                                        scene_id=self.scene_ids.fresh(request.seed))
            self.world.load_scene(scene)
        except (ValueError, KeyError) as err:
            response.success, response.message = False, f"scene refused: {err}"
            self.health.report(ERROR, request.scene.scene_id, response.message)
            return response
        response.scene = self._scene_msg()
        self.scene_pub.publish(response.scene)
        self._publish_image(response.scene.header)
        response.success, response.message = True, f"scene {scene.scene_id} loaded"
        return response

    def _place(self, request, response):
        if self.world.scene is None:
            response.success, response.message = False, "no scene loaded; call reset_scene first"
            return response
        try:
            result = self.world.place_block(request.block_id, request.place_id,
                                            request.placed_by or "instructor", request.use_arm)
        except (KeyError, ValueError) as err:
            response.success, response.message = False, str(err).strip("'\"")
            return response
        response.success, response.message = result.success, result.message
        response.placement = self._last_placement
        return response

    def _on_placement(self, result) -> None:
        msg = Placement(header=Header(stamp=self.get_clock().now().to_msg(), frame_id="world"),
                        scene_id=self.world.scene.scene_id, block_id=result.block_id,
                        place_id=result.place_id, placed_by=result.placed_by,
                        success=result.success, message=result.message,
                        final_pose=pose_msg(*result.final_pose))
        self._last_placement = msg
        self.placement_pub.publish(msg)
        self._publish_image(msg.header)

    def _on_image_matched(self, status) -> None:
        if status.current_count_change > 0 and self._shown_header is not None:
            self._publish_image(self._shown_header)

    def _publish_image(self, header: Header) -> None:
        """
        Publish the table seen from the top camera, stamped like what it shows.

        What it shows is a scene or a placement.
        """
        self._shown_header = header
        w, h = self.p["image_width"], self.p["image_height"]
        if w <= 0 or h <= 0 or self.image_pub.get_subscription_count() == 0:
            return
        rgb = self.world.render("top", w, h)
        self.image_pub.publish(Image(header=header, height=h, width=w, encoding="rgb8",
                                     is_bigendian=0, step=3 * w, data=rgb.tobytes()))

    def close(self) -> None:
        self.world.close()


def main(args=None) -> int:
    return spin_node(WorldNode, args)


if __name__ == "__main__":
    sys.exit(main())
