"""Names and QoS of the teaching graph, shared by every node and tool.

All nodes run in the ``pbd`` namespace and use relative names, so ``scene`` is
``/pbd/scene`` and the world's private ``~/reset_scene`` is ``/pbd/world/reset_scene``.
State that a late joiner needs at once (the scene, the model, the last execution, the
demonstration history) is *latched*: reliable and transient_local.
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

NAMESPACE = "pbd"

# Topics (relative to the namespace)
SCENE = "scene"                        # pbd_msgs/Scene, latched
SCENE_IMAGE = "scene_image"            # sensor_msgs/Image rgb8 top view, latched (world)
PLACEMENTS = "placements"              # pbd_msgs/Placement, events
DEMONSTRATIONS = "demonstrations"      # pbd_msgs/Demonstration, latched history
MODEL = "model"                        # pbd_msgs/TaskModel, latched
EXECUTIONS = "executions"              # pbd_msgs/ExecutionReport, latched
JUDGMENTS = "judgments"                # pbd_msgs/Judgment, latched history
STATUS = "status"                      # pbd_msgs/NodeStatus, latched history
PROPOSAL = "proposal"                  # pbd_msgs/Scene, latched: the scene the robot asks for
FEATURE_QUESTION = "feature_question"  # pbd_msgs/FeatureQuestion, latched

# Services
JUDGE = "judge"                                  # pbd_msgs/Judge (executor)
ANSWER_FEATURE_QUESTION = "answer_feature_question"  # pbd_msgs/AnswerFeatureQuestion (learner)
WORLD_RESET = "world/reset_scene"                # pbd_msgs/ResetScene (world, ~/reset_scene)
WORLD_PLACE = "world/place_block"                # pbd_msgs/PlaceBlock (world, ~/place_block)
OBSERVER_FINISH = "observer/finish"              # pbd_msgs/FinishDemonstration (observer)


def latched(depth: int = 1) -> QoSProfile:
    """Reliable + transient_local: late subscribers get the last ``depth`` samples."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


def events(depth: int = 50) -> QoSProfile:
    """Reliable + volatile: a stream of events for whoever listens now."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)


# The demonstration history is latched deep enough to re-deliver a whole teaching
# session to a learner that restarts; the learner de-duplicates by id.
DEMONSTRATION_HISTORY = 200
