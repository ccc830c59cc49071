# The teaching graph: world, observer, learner, proposer, executor and the scripted instructor.
#   ros2 launch pbd_sim teach.launch.yaml strategy:=exact      (full ROS 2 install)
#   ./pbd launch pbd_sim teach.launch.yaml strategy:=exact     (this repository)
#   ./pbd launch pbd_sim teach.launch.yaml strategy:=exact ask_features:=true answer_questions:=true
#     (the robot asks whether features matter, the instructor answers before it judges)
# The launch ends when the instructor does: exit code 0 when the robot learned the task.
# Every node is respawned when it dies (respawn:=false to turn it off); the instructor only
# when a signal killed it, so that its own exit still ends the launch (see pbd launch --help).
#   ./pbd launch pbd_sim teach.launch.yaml perception:=true
#     (also the perception node, reading the world's camera onto /pbd/detections; the
#     learner still learns from the observer's readings of the scene)
#   ./pbd launch pbd_sim teach.launch.yaml observer:=camera
#     (the observer builds every demonstration from what the camera saw; starts perception)
launch:
- arg: {name: task, default: task1, description: "hidden matching rule",
         choice: [{value: task1}, {value: task2}, {value: task3}, {value: task4}, {value: task5}]}
- arg: {name: strategy, default: paper, description: "learning strategy",
         choice: [{value: paper}, {value: jmi}, {value: exact}, {value: robust}]}
- arg: {name: ask_features, default: "false", description: "the robot asks whether a feature matters (strategy exact)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: max_questions, default: "2", description: "the robot asks at most this many questions after each demonstration"}
- arg: {name: answer_questions, default: "false", description: "the instructor answers the robot's questions truthfully",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: ask_suspects, default: "true", description: "the robot asks whether a suspected placement was a mistake (strategy robust)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: mistakes, default: "0", description: "the instructor puts this many blocks on a wrong place, among its first mistakes_within demonstrations"}
- arg: {name: mistakes_within, default: "2", description: "the demonstrations the instructor's mistakes fall in (12: as pbd compare --mistakes)"}
- arg: {name: mistake_rate, default: "0.0", description: "the instructor puts each block on a wrong place with this probability"}
- arg: {name: corrections, default: "false", description: "after a wrong execution the instructor says where the misplaced blocks belong",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: max_corrections, default: "3", description: "with corrections: how many times one demonstration's executions are corrected before the instructor demonstrates again"}
- arg: {name: instructor, default: random, description: "which scenes the instructor shows",
         choice: [{value: random}, {value: deliberate}]}
- arg: {name: seed, default: "1", description: "seed of the instructor's scenes"}
- arg: {name: max_demonstrations, default: "24", description: "the instructor gives up after this many"}
- arg: {name: follow_proposals, default: "false", description: "demonstrate the scenes the robot proposes",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: use_arm, default: "true", description: "the robot executes with the arm (false: moves blocks directly, faster)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: gui, default: "false", description: "open the pybullet GUI window",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: perception, default: "false", description: "start the perception node: it reads every block and place from the camera's frames onto /pbd/detections",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: observer, default: truth, description: "where demonstrations come from: truth (the world's scene and placements) or camera (what the perception node saw; starts it)",
         choice: [{value: truth}, {value: camera}]}
- arg: {name: frame_wait, default: "10.0", description: "observer:=camera: seconds a Finish waits for a camera frame newer than the last placement"}
- arg: {name: camera_noise, default: realistic, description: "how the world's camera sees the scene (light, shades, pixel noise, calibration error)",
         choice: [{value: none}, {value: realistic}, {value: hard}]}
- arg: {name: camera_rate, default: "2.0", description: "camera frames per second while a block moves (0.0: only after each settled change; a number with a point, as ROS types it)"}
- arg: {name: session, default: "$(command 'python3 -m pbd_tools.session_folders new')",
         description: "teaching session: every node keeps its state in ~/.ros/pbd/sessions/SESSION/ (default: a fresh one per launch; name a session to resume it, pbd sessions lists them)"}
- arg: {name: database, default: "", description: "the learner's demonstration store (default: learner.sqlite3 of the session)"}
- arg: {name: fresh_start, default: "false", description: "forget the stored demonstrations on start (a fresh session has none; a resumed one keeps its own unless this is true)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: log_level, default: info, description: "log level of the world, observer, learner and executor",
         choice: [{value: debug}, {value: info}, {value: warn}, {value: error}, {value: fatal}]}
- arg: {name: respawn, default: "true", description: "restart a node that dies (the instructor only when killed by a signal: its own exit ends the launch)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: respawn_delay, default: "1.0", description: "seconds between a node's death and its restart"}
- arg: {name: namespace, default: "", description: "outer namespace: the graph runs in /NAMESPACE/pbd (default '': /pbd), so several graphs share one ROS domain; tools: pbd --namespace NAMESPACE"}
# Every node below in /$(var namespace)/pbd: launch_ros puts each node's relative namespace
# 'pbd' under the pushed one (with namespace '' it is /pbd).
- push-ros-namespace: {namespace: $(var namespace)}

- node:
    pkg: pbd_sim
    exec: world
    name: world
    namespace: pbd
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    args: --ros-args --log-level $(var log_level)
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: task, value: $(var task)}
    - {name: gui, value: $(var gui)}
    - {name: camera_noise, value: $(var camera_noise)}
    - {name: camera_rate, value: $(var camera_rate)}

- node:
    pkg: pbd_sim
    exec: perception
    name: perception
    namespace: pbd
    if: $(or $(var perception) $(equals $(var observer) camera))
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}

- node:
    pkg: pbd_sim
    exec: observer
    name: observer
    namespace: pbd
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    args: --ros-args --log-level $(var log_level)
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: source, value: $(var observer)}
    - {name: frame_wait, value: $(var frame_wait)}

- node:
    pkg: pbd_learner
    exec: learner
    name: learner
    namespace: pbd
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    args: --ros-args --log-level $(var log_level)
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: strategy, value: $(var strategy)}
    - {name: task, value: $(var task)}
    - {name: ask_features, value: $(var ask_features)}
    - {name: ask_suspects, value: $(var ask_suspects)}
    - {name: max_questions, value: $(var max_questions)}
    - {name: database, value: $(var database)}
    - {name: fresh_start, value: $(var fresh_start)}

- node:
    pkg: pbd_sim
    exec: proposer
    name: proposer
    namespace: pbd
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    args: --ros-args --log-level $(var log_level)
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: task, value: $(var task)}

- node:
    pkg: pbd_sim
    exec: executor
    name: executor
    namespace: pbd
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    args: --ros-args --log-level $(var log_level)
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: use_arm, value: $(var use_arm)}

- node:
    pkg: pbd_sim
    exec: instructor
    name: instructor
    namespace: pbd
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    output: screen
    on_exit: shutdown
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: task, value: $(var task)}
    - {name: instructor, value: $(var instructor)}
    - {name: seed, value: $(var seed)}
    - {name: max_demonstrations, value: $(var max_demonstrations)}
    - {name: follow_proposals, value: $(var follow_proposals)}
    - {name: answer_questions, value: $(var answer_questions)}
    - {name: mistakes, value: $(var mistakes)}
    - {name: mistakes_within, value: $(var mistakes_within)}
    - {name: mistake_rate, value: $(var mistake_rate)}
    - {name: corrections, value: $(var corrections)}
    - {name: max_corrections, value: $(var max_corrections)}
