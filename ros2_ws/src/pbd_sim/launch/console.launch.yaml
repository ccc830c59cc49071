# The teaching graph with a person as the instructor: world, observer, learner, proposer,
# executor and the teaching console (a web page on localhost), no scripted instructor.
#   ros2 launch pbd_sim console.launch.yaml port:=8080          (full ROS 2 install)
#   ./pbd launch pbd_sim console.launch.yaml port:=8080         (this repository)
#   ./pbd teach                                                 (the same, and opens the page)
# Runs until Ctrl-C.
launch:
- arg: {name: task, default: task1, description: "matching rule the world samples scenes for",
         choice: [{value: task1}, {value: task2}, {value: task3}, {value: task4}, {value: task5}]}
- arg: {name: strategy, default: robust, description: "learning strategy",
         choice: [{value: paper}, {value: jmi}, {value: exact}, {value: robust}]}
- arg: {name: ask_features, default: "false", description: "the robot asks whether a feature matters (strategy exact) and acts after the answer (pbd answer)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: ask_suspects, default: "true", description: "the robot asks whether a suspected placement was a mistake (strategy robust)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: max_questions, default: "2", description: "the robot asks at most this many questions after each demonstration"}
- arg: {name: port, default: "8080", description: "HTTP port of the console on 127.0.0.1 (0: a free one)"}
- arg: {name: seed, default: "1", description: "seed of the console's scenes"}
- arg: {name: use_arm, default: "true", description: "the robot executes with the arm (false: moves blocks directly)",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: gui, default: "false", description: "open the pybullet GUI window",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: perception, default: "true", description: "start the perception node: it reads every block and place from the camera's frames onto /pbd/detections",
         choice: [{value: "true"}, {value: "false"}]}
- arg: {name: observer, default: truth, description: "where demonstrations come from: truth (the world's scene and placements) or camera (what the perception node saw; starts it)",
         choice: [{value: truth}, {value: camera}]}
- arg: {name: frame_wait, default: "10.0", description: "observer:=camera: seconds a Finish waits for a camera frame newer than the last placement"}
- arg: {name: camera_noise, default: realistic, description: "how the world's camera sees the scene (light, shades, pixel noise, calibration error)",
         choice: [{value: none}, {value: realistic}, {value: hard}]}
- arg: {name: camera_rate, default: "2.0", description: "camera frames per second while a block moves (0.0: only after each settled change; a number with a point, as ROS types it)"}
- arg: {name: speed, default: "0.0", description: "the world's physics at this multiple of real time (1.0: the arm moves at a real arm's pace; 0: as fast as possible)"}
- arg: {name: session, default: "$(command 'python3 -m pbd_tools.session_folders new')",
         description: "teaching session: every node keeps its state in ~/.ros/pbd/sessions/SESSION/ (default: a fresh one per launch; name a session to resume it, pbd sessions lists them)"}
- arg: {name: database, default: "", description: "the learner's demonstration store (default: learner.sqlite3 of the session)"}
- arg: {name: fresh_start, default: "false", description: "forget the stored demonstrations on start (a fresh session has none; a resumed one keeps its own unless this is true)",
         choice: [{value: "true"}, {value: "false"}]}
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
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: task, value: $(var task)}
    - {name: gui, value: $(var gui)}
    - {name: camera_noise, value: $(var camera_noise)}
    - {name: camera_rate, value: $(var camera_rate)}
    - {name: speed, value: $(var speed)}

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
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: use_arm, value: $(var use_arm)}

- node:
    pkg: pbd_sim
    exec: console
    name: console
    namespace: pbd
    respawn: $(var respawn)
    respawn_delay: $(var respawn_delay)
    output: screen
    param:
    - {from: $(find-pkg-share pbd_sim)/config/pbd.yaml}
    - {name: session, value: $(var session)}
    - {name: port, value: $(var port)}
    - {name: seed, value: $(var seed)}
    - {name: camera, value: $(var perception)}
