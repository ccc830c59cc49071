"""
The Franka Panda of ``pybullet_data`` with a suction-style grasp.

Motion: a Cartesian straight line from the tool's current position to the goal is cut
into waypoints ``WAYPOINT_SPACING`` apart; every waypoint is solved by pybullet's damped
least-squares IK, warm-started from the previous waypoint's solution and refined until the
tool point is within ``IK_TOLERANCE`` (the arm is moved virtually while planning and put
back before the physics steps again). If any waypoint stays farther than the tolerance the
move is refused as unreachable. The joint targets then go to the position motors, a fixed
number of physics steps per waypoint, followed by at most ``SETTLE_STEPS`` steps for the
tool to come within ``ARRIVE_TOLERANCE`` of the goal; step counts are the only limits.

Parking: ``HOME`` is out of the pictures: no link is over the table as the overhead
camera shows it (every link's bounding box projects below the block homes and places in
the top view; ``tests/pbd_sim/test_arm_parking.py``). A loaded scene starts with the arm
there, and :meth:`PandaArm.park` brings it back in joint space, each joint at most at the
Panda's speed limit (less than half of one block's move), so that the person judging an
execution sees every block.

Grasp: like the suction gripper of ravens, the grasp is a fixed constraint between the
tool (the pad of the closed fingers) and the block, created only when the tool touches
the block's top face; releasing removes it. The fingers and hand do not collide with
blocks (the "suction cup" is an abstraction of the fingers), so grasping among neighbours
cannot knock them over.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pybullet_data

ARM_JOINTS = tuple(range(7))
FINGER_JOINTS = (9, 10)
GRASP_LINK = 11                  # panda_grasptarget, between the finger pads
TOOL_OFFSET = 0.0115             # m, fingertip pads lie this far below the grasp target
HOME = (0.0, -1.0, 0.0, -2.6, 0.0, 1.7, np.pi / 4)
LOWER = (-2.9671, -1.8326, -2.9671, -3.1416, -2.9671, -0.0873, -2.9671)
UPPER = (2.9671, 1.8326, 2.9671, 0.0, 2.9671, 3.8223, 2.9671)
FORCES = (87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0)   # N m, the Panda's joint torque limits
SPEEDS = (2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61)   # rad/s, the Panda's joint speed limits
STEP_RATE = 240.0                # physics steps per second (the world's TIME_STEP)
JOINT_TOLERANCE = 0.01           # rad, a joint move has arrived when every joint is this close

WAYPOINT_SPACING = 0.01          # m between Cartesian waypoints
STEPS_PER_WAYPOINT = 2           # at 240 Hz: 1.2 m/s tool speed (the Panda allows 1.7)
POSITION_GAIN = 0.1              # higher gains overshoot at this speed (tool below the goal)
SETTLE_STEPS = 120
IK_TOLERANCE = 0.005             # m
ARRIVE_TOLERANCE = 0.003         # m
GRASP_TOLERANCE = 0.006          # m, tool-to-top-face distance that counts as touching
_AT_REST = [[0.0]] * len(ARM_JOINTS)   # joint velocities of a virtual (planning) pose


@dataclass(frozen=True)
class MoveResult:
    success: bool
    message: str
    steps: int = 0


class PandaArm:
    """A fixed-base Panda at ``base_position`` in the client ``bc``, tool pointing down."""

    def __init__(self, bc, base_position=(0.0, 0.0, 0.0)):
        self.bc = bc
        bc.setAdditionalSearchPath(pybullet_data.getDataPath())
        self.body = bc.loadURDF("franka_panda/panda.urdf", basePosition=base_position,
                                useFixedBase=True)
        self.down = bc.getQuaternionFromEuler([np.pi, 0.0, 0.0])
        self._grasp = None           # (block body, constraint id) while holding
        self.reset()

    # ---------------------------------------------------------------- state
    def reset(self) -> None:
        """Joints to HOME with zero velocity, fingers closed, nothing held."""
        self.release()
        for j, q in zip(ARM_JOINTS, HOME):
            self.bc.resetJointState(self.body, j, q, 0.0)
        for j in FINGER_JOINTS:
            self.bc.resetJointState(self.body, j, 0.0, 0.0)
        self._hold(HOME)
        self.bc.setJointMotorControlArray(self.body, list(FINGER_JOINTS),
                                          self.bc.POSITION_CONTROL, targetPositions=[0.0, 0.0],
                                          forces=[20.0, 20.0])

    def joints(self) -> np.ndarray:
        return np.array([s[0] for s in self.bc.getJointStates(self.body, list(ARM_JOINTS))])

    def tool_position(self) -> np.ndarray:
        """World position of the suction pad (below the grasp target along the tool axis)."""
        s = self.bc.getLinkState(self.body, GRASP_LINK, computeForwardKinematics=True)
        rot = np.array(self.bc.getMatrixFromQuaternion(s[5])).reshape(3, 3)
        return np.array(s[4]) + rot[:, 2] * TOOL_OFFSET

    def ignore_collisions_with(self, body: int) -> None:
        """Let the hand and fingers pass through ``body`` (see the module docstring)."""
        for link in (8, 9, 10):
            self.bc.setCollisionFilterPair(self.body, body, link, -1, 0)

    @property
    def holding(self):
        return None if self._grasp is None else self._grasp[0]

    # ---------------------------------------------------------------- kinematics
    def _set_virtual(self, q) -> None:
        # One call for the seven joints (the same state as seven resetJointState calls): it
        # runs twice a waypoint's IK iteration, and was a tenth of the world's CPU.
        self.bc.resetJointStatesMultiDof(self.body, list(ARM_JOINTS), [[float(v)] for v in q],
                                         _AT_REST)

    def _solve(self, tool_goal: np.ndarray, q0) -> tuple[np.ndarray, float]:
        """IK for the tool point at ``tool_goal`` starting from joints ``q0``: (joints, error)."""
        link_goal = tool_goal + np.array([0.0, 0.0, TOOL_OFFSET])  # tool axis points down
        q = np.asarray(q0, dtype=float)
        err = np.inf
        for _ in range(8):
            self._set_virtual(q)
            sol = self.bc.calculateInverseKinematics(self.body, GRASP_LINK, link_goal.tolist(),
                                                     self.down, maxNumIterations=50,
                                                     residualThreshold=1e-5)
            q = np.clip(np.array(sol[:7]), LOWER, UPPER)
            self._set_virtual(q)
            err = float(np.linalg.norm(self.tool_position() - tool_goal))
            if err < IK_TOLERANCE / 10:
                break
        return q, err

    def plan(self, goal) -> tuple[list[np.ndarray] | None, str]:
        """Joint waypoints of a straight tool path to ``goal``, or (None, reason)."""
        goal = np.asarray(goal, dtype=float)
        saved = [(s[0], s[1]) for s in self.bc.getJointStates(self.body, list(ARM_JOINTS))]
        start = self.tool_position()
        n = max(1, int(np.ceil(np.linalg.norm(goal - start) / WAYPOINT_SPACING)))
        path, q, reason = [], self.joints(), ""
        try:
            for k in range(1, n + 1):
                point = start + (goal - start) * k / n
                q, err = self._solve(point, q)
                if err > IK_TOLERANCE:
                    reason = (f"unreachable: no arm pose puts the tool at "
                              f"({point[0]:.3f}, {point[1]:.3f}, {point[2]:.3f}) m "
                              f"(closest {err:.3f} m away) on the way to "
                              f"({goal[0]:.3f}, {goal[1]:.3f}, {goal[2]:.3f}) m")
                    return None, reason
                path.append(q)
        finally:
            for j, (pos, vel) in zip(ARM_JOINTS, saved):
                self.bc.resetJointState(self.body, j, pos, vel)
        return path, reason

    # ---------------------------------------------------------------- motion
    def _hold(self, q) -> None:
        self.bc.setJointMotorControlArray(self.body, list(ARM_JOINTS), self.bc.POSITION_CONTROL,
                                          targetPositions=list(q), forces=list(FORCES),
                                          positionGains=[POSITION_GAIN] * 7,
                                          velocityGains=[1.0] * 7)

    def move_to(self, goal) -> MoveResult:
        """Move the tool along a straight line to ``goal`` (world metres)."""
        path, reason = self.plan(goal)
        if path is None:
            return MoveResult(False, reason, 0)
        steps = 0
        for q in path:
            self._hold(q)
            for _ in range(STEPS_PER_WAYPOINT):
                self.bc.stepSimulation()
                steps += 1
        goal = np.asarray(goal, dtype=float)
        for _ in range(SETTLE_STEPS):
            if np.linalg.norm(self.tool_position() - goal) < ARRIVE_TOLERANCE:
                return MoveResult(True, "arrived", steps)
            self.bc.stepSimulation()
            steps += 1
        err = np.linalg.norm(self.tool_position() - goal)
        if err < ARRIVE_TOLERANCE:
            return MoveResult(True, "arrived", steps)
        return MoveResult(False, f"arm stopped {err:.3f} m short of the goal after {steps} "
                                 f"steps", steps)

    def move_joints(self, goal, what: str) -> MoveResult:
        """
        Move to the joint configuration ``goal`` along a straight line in joint space.

        The line is cut into one target per physics step so that no joint goes faster
        than its limit (:data:`SPEEDS`); then at most ``SETTLE_STEPS`` steps until every
        joint is within :data:`JOINT_TOLERANCE` of ``goal``.
        """
        q0, goal = self.joints(), np.asarray(goal, dtype=float)
        n = max(1, int(np.ceil(np.max(np.abs(goal - q0) / SPEEDS) * STEP_RATE)))
        for k in range(1, n + 1):
            self._hold(q0 + (goal - q0) * k / n)
            self.bc.stepSimulation()
        steps = n
        while np.max(np.abs(self.joints() - goal)) > JOINT_TOLERANCE:
            if steps - n >= SETTLE_STEPS:
                return MoveResult(False, f"{what}: the arm stopped "
                                  f"{np.max(np.abs(self.joints() - goal)):.3f} rad short",
                                  steps)
            self.bc.stepSimulation()
            steps += 1
        return MoveResult(True, what, steps)

    def at(self, q) -> bool:
        """Whether every joint is within :data:`JOINT_TOLERANCE` of ``q``."""
        return bool(np.max(np.abs(self.joints() - np.asarray(q))) <= JOINT_TOLERANCE)

    @property
    def parked(self) -> bool:
        return self.at(HOME)

    def park(self) -> MoveResult:
        """Move to ``HOME``, out of the pictures (module docstring); nothing if there."""
        return MoveResult(True, "parked") if self.parked else self.move_joints(HOME, "park")

    # ---------------------------------------------------------------- grasp
    def grasp(self, block: int, top_z: float) -> MoveResult:
        """Attach ``block`` if the pad touches its top face (at height ``top_z``)."""
        if self._grasp is not None:
            return MoveResult(False, "already holding a block")
        tool = self.tool_position()
        pos, orn = self.bc.getBasePositionAndOrientation(block)
        gap = np.hypot(tool[0] - pos[0], tool[1] - pos[1]), abs(tool[2] - top_z)
        if max(gap) > GRASP_TOLERANCE:
            return MoveResult(False, f"suction missed the block: pad {gap[0]:.3f} m off center, "
                                     f"{gap[1]:.3f} m from the top face")
        s = self.bc.getLinkState(self.body, GRASP_LINK, computeForwardKinematics=True)
        inv_pos, inv_orn = self.bc.invertTransform(s[4], s[5])
        rel_pos, rel_orn = self.bc.multiplyTransforms(inv_pos, inv_orn, pos, orn)
        cid = self.bc.createConstraint(self.body, GRASP_LINK, block, -1, self.bc.JOINT_FIXED,
                                       [0, 0, 0], parentFramePosition=rel_pos,
                                       childFramePosition=[0, 0, 0],
                                       parentFrameOrientation=rel_orn)
        self.bc.changeConstraint(cid, maxForce=50.0)
        self._grasp = (block, cid)
        return MoveResult(True, "grasped")

    def grasp_nearest(self, blocks) -> tuple[MoveResult, int | None]:
        """
        Grasp (:meth:`grasp`) the block whose top face is nearest the pad: (result, body).

        ``blocks``: (body, top face height) of every block the pad may meet. The one whose
        top face's center is nearest the pad is tried; if the pad does not touch it, none
        is grasped (the body returned is None).
        """
        if not blocks:
            return MoveResult(False, "no block to grasp"), None
        tool = self.tool_position()

        def gap(item):
            (x, y, _), _ = self.bc.getBasePositionAndOrientation(item[0])
            return float(np.linalg.norm([tool[0] - x, tool[1] - y, tool[2] - item[1]]))
        body, top = min(blocks, key=gap)
        result = self.grasp(body, top)
        return result, body if result.success else None

    def release(self) -> None:
        if self._grasp is not None:
            self.bc.removeConstraint(self._grasp[1])
            self._grasp = None
