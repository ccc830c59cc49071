# Parameters of the teaching graph (every node runs in /pbd, or /NAME/pbd with namespace:=NAME:
# the keys /**/pbd/NODE match both). Launch arguments override the values they name;
# see launch/teach.launch.yaml.
/**/pbd/world:
  ros__parameters:
    task: task1
    gui: false
    speed: 0.0
    camera_rate: 2.0        # camera frames per second while a block moves (0: after changes only)
    camera_noise: realistic # none, realistic, hard

/pbd/perception:
  ros__parameters:
    track_distance: 0.06    # metres an object may move between frames and keep its id
    track_frames: 5

/**/pbd/observer:
  ros__parameters:
    source: truth           # truth (the world's scene and placements) or camera (detections)
    frame_wait: 10.0        # camera: seconds a Finish waits for a frame newer than the last move
    misread_rate: 0.0
    seed: 0

/**/pbd/learner:
  ros__parameters:
    strategy: paper
    database: ""           # "": learner.sqlite3 of the session (see launch/teach.launch.yaml)
    fresh_start: false
    ask_suspects: true
    ask_features: false
    max_questions: 2
    max_instances: 2000    # a larger demonstration is refused (counted before it is read)

/**/pbd/executor:
  ros__parameters:
    seed: 1000
    use_arm: true
    threshold: 0.5
    step_timeout: 120.0
    auto_execute: true

/**/pbd/proposer:
  ros__parameters:
    task: task1
    pool: 32
    seed: 2000

/**/pbd/instructor:
  ros__parameters:
    task: task1
    instructor: random
    seed: 1
    max_demonstrations: 24
    use_arm: false
    follow_proposals: false
    answer_questions: false
    mistakes: 0
    mistakes_within: 2
    mistake_rate: 0.0
    corrections: false
    stop_when: converged
    step_timeout: 120.0
