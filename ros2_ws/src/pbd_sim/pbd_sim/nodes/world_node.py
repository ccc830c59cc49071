"""
The world node: owns the pybullet tabletop and carries out placements.

Services ``~/reset_scene`` (sample a scene from a seed, under a new id every time:
:mod:`pbd_sim.scene_ids`; or load a given one, which keeps its id) and
``~/place_block`` (move a block onto a place, by hand or with the arm; used by the
observer's and console's placements), and the action ``~/pick_place``: the same move
(one piece of code does both), with feedback on each phase as it begins (approach,
grasp, carry, release). Cancelling a ``pick_place`` goal stops at a safe point: before
the grasp, the block stays untouched where it stands (result: not placed, goal
canceled); once the block is held the move runs on to the release, and the goal ends
canceled with the placement in the result. A block is never left floating. The world
does one thing at a time: a reset, a placement or a goal waits for the one running.
Publishes the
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
speed : float, default 0.0
    Run the physics at this multiple of real time (1.0: the arm moves as fast as the real
    one, to watch it or stop it in time; 0: as fast as the computer can).

"""
from __future__ import annotations

import sys
import threading

from rclpy.action import ActionServer, CancelResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node
from sensor_msgs.msg import Image
from std_msgs.msg import Header

from pbd_msgs.action import PickPlace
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
    Param("speed", 0.0, "physics at this multiple of real time (0: as fast as possible)",
          read_only=True, minimum=0.0),
)


class WorldNode(Node):

    def __init__(self, **kwargs):
        super().__init__("world", **kwargs)
        self.p = declare_parameters(self, PARAMETERS)
        self.rule = TASKS[self.p["task"]]
        self.world = TabletopWorld(gui=self.p["gui"], speed=self.p["speed"])
        self._busy = threading.RLock()   # pybullet and the scene: one user at a time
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
        # Reentrant: a cancel request must be taken while a goal moves the arm.
        group = ReentrantCallbackGroup()
        self.create_service(ResetScene, graph.WORLD_RESET.private_name, self._reset,
                            callback_group=group)
        self.create_service(PlaceBlock, graph.WORLD_PLACE.private_name, self._place,
                            callback_group=group)
        self.pick_place = ActionServer(self, PickPlace, graph.PICK_PLACE.private_name,
                                       self._pick_place, callback_group=group,
                                       cancel_callback=lambda goal: CancelResponse.ACCEPT)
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
        with self._busy:
            return self._reset_locked(request, response)

    def _reset_locked(self, request, response):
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
        response.success, response.message, response.placement = self._move(request)
        return response

    def _pick_place(self, goal_handle):
        """Serve one ``pick_place`` goal: phase feedback, cancel at the safe point."""
        goal = goal_handle.request

        def progress(phase: str) -> bool:
            goal_handle.publish_feedback(PickPlace.Feedback(
                phase=phase, block_id=goal.block_id, place_id=goal.place_id))
            return not (phase == PickPlace.Feedback.PHASE_GRASP
                        and goal_handle.is_cancel_requested)

        success, message, placement = self._move(goal, progress)
        if goal_handle.is_cancel_requested:
            goal_handle.canceled()
        elif success:
            goal_handle.succeed()
        else:
            goal_handle.abort()
        return PickPlace.Result(success=success, message=message, placement=placement)

    def _move(self, request, progress=None) -> tuple[bool, str, Placement]:
        """
        Carry out a PlaceBlock request or PickPlace goal: (success, message, placement).

        The placement is the one published on ``placements`` (empty when the move was
        refused or stopped before the grasp, which publishes nothing).
        """
        with self._busy:
            if self.world.scene is None:
                return False, "no scene loaded; call reset_scene first", Placement()
            self._last_placement = Placement()
            try:
                result = self.world.place_block(request.block_id, request.place_id,
                                                request.placed_by or "instructor",
                                                request.use_arm, progress)
            except (KeyError, ValueError) as err:
                return False, str(err).strip("'\""), Placement()
            return result.success, result.message, self._last_placement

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
            with self._busy:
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
        self.pick_place.destroy()
        with self._busy:
            self.world.close()


def main(args=None) -> int:
    # Two threads: one moves the arm for a goal, the other takes its cancel request.
    return spin_node(WorldNode, args, threads=2)


if __name__ == "__main__":
    sys.exit(main())
