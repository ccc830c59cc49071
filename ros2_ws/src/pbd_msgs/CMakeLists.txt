cmake_minimum_required(VERSION 3.8)
project(pbd_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(action_msgs REQUIRED)

set(msg_files
  "msg/Attribute.msg"
  "msg/SceneObject.msg"
  "msg/Scene.msg"
  "msg/Placement.msg"
  "msg/Instance.msg"
  "msg/ReadingScores.msg"
  "msg/Demonstration.msg"
  "msg/DecisionNode.msg"
  "msg/LearningStep.msg"
  "msg/FeatureSubset.msg"
  "msg/TaskModel.msg"
  "msg/ExecutedPlacement.msg"
  "msg/ExecutionReport.msg"
  "msg/Correction.msg"
  "msg/Judgment.msg"
  "msg/Question.msg"
  "msg/Suspect.msg"
  "msg/PlacementRecord.msg"
  "msg/DemonstrationRecord.msg"
  "msg/DemonstrationHistory.msg"
  "msg/NodeStatus.msg"
  "msg/FeatureDomain.msg"
  "msg/FeatureSchema.msg"
  "msg/MoveOutcome.msg"
  "msg/ObjectHypothesis.msg"
  "msg/AttributeReading.msg"
  "msg/BoundingBox2D.msg"
  "msg/Detection.msg"
  "msg/Detections.msg"
)
set(srv_files
  "srv/ResetScene.srv"
  "srv/PlaceBlock.srv"
  "srv/FinishDemonstration.srv"
  "srv/Judge.srv"
  "srv/AnswerQuestion.srv"
  "srv/RetractDemonstration.srv"
)
set(action_files
  "action/PickPlace.action"
  "action/ExecuteModel.action"
  "action/PlaceBlocks.action"
)

rosidl_generate_interfaces(${PROJECT_NAME}
  ${msg_files}
  ${srv_files}
  ${action_files}
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs action_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
