"""The PyBullet world: ground, perimeter walls, cylinders, beacon and the snake.

One ``World`` owns one PyBullet client and is reused across episodes: ``reset()`` calls
``resetSimulation`` and rebuilds, which (unlike ``restoreState``) leaves nothing of the
previous episode's contacts or motor state behind, so any evaluation order gives the
same results bit for bit.

Every obstacle is a static body of its own; ``obstacle_keys`` maps body ids to what they
are (a cylinder, the beacon, or one side of the wall), so one ``getContactPoints(snake)``
per physics step names every obstacle touched.
"""

from __future__ import annotations

import dataclasses
import math
import re

import numpy as np

from snakeneat import contract
from snakeneat.task import Robot, TaskConfig
from snakeneat.train.sim import robot as robot_mod
from snakeneat.train.sim.arena import Layout
from snakeneat.train.sim.bullet import pybullet as p
from snakeneat.train.sim.bullet import pybullet_data


@dataclasses.dataclass(frozen=True)
class BodyState:
    """Where the snake is after a control step."""

    head_xy: tuple[float, float]
    head_yaw_rad: float
    centroid_xy: tuple[float, float]
    heading_rad: float  # body heading about the goal axis (+y), anticlockwise positive
    link_xy: np.ndarray  # (num_links, 2), head first
    touched_by: dict  # obstacle key in contact during the step -> the segment nearest the head that touched it (0 = head)

    @property
    def touched(self):
        """The obstacle keys in contact during the step."""
        return self.touched_by.keys()


def body_heading(link_xy) -> float:
    """Heading of the whole body about +y from the mean link direction (tail to head).

    The head's own yaw sways about +-50 degrees with the gait; the mean of the unit vectors
    from each link to the one in front of it does not. Plain floats: for 9 points this is
    several times faster than numpy.
    """
    mx = my = 0.0
    for (xa, ya), (xb, yb) in zip(link_xy[:-1], link_xy[1:]):
        dx, dy = xa - xb, ya - yb
        n = math.hypot(dx, dy)
        mx += dx / n
        my += dy / n
    return math.atan2(-mx, my)


class World:
    def __init__(self, layout: Layout, task: TaskConfig, wall_geometry: str = "boxes", visuals: bool = False):
        """``wall_geometry``: "boxes" (one box per side, the default) or "cubes" (the paper's
        0.5 m cubes, one collision object each: what the paper-style benchmark path uses).
        ``visuals``: give the obstacles visual shapes, for ``render`` (training needs none)."""
        self.visuals = visuals
        if wall_geometry not in ("boxes", "cubes"):
            raise ValueError(f"wall_geometry must be 'boxes' or 'cubes', not {wall_geometry!r}")
        self.wall_geometry = wall_geometry
        self.layout = layout
        self.task = task
        self.robot = task.robot  # this episode's: reset() may take another (a perturbed robot)
        self.client = p.connect(p.DIRECT)
        self.obstacle_keys: dict[int, tuple[str, int]] = {}
        self.snake = -1
        self.joints: list[int] = []  # PyBullet indices of the body joints, head first
        self.reset()

    def close(self) -> None:
        """Disconnect, once. The client is forgotten before it is disconnected: a signal turned
        into an exception (SignalsAsInterrupt) runs its handler just after the C call returns,
        and a second close() would then disconnect a client that is gone, or that PyBullet has
        since given to another World."""
        client, self.client = self.client, -1
        if client >= 0:
            p.disconnect(physicsClientId=client)

    def __del__(self) -> None:  # a World dropped without close() must not leak its client
        try:
            self.close()
        except Exception:
            pass

    # -- building -------------------------------------------------------------------------
    def reset(self, start_offset: tuple[float, float, float] = (0.0, 0.0, 0.0), robot: Robot | None = None) -> BodyState:
        """Rebuild the world with the snake at the layout's start (plus dx, dy, dyaw_rad); the
        task's robot, or ``robot`` for this episode (its sizes must be the task's: the URDF is
        built once per robot shape; its masses, friction and servo may differ)."""
        self.robot = robot or self.task.robot
        shape = self.task.robot
        if dataclasses.replace(self.robot, link_mass_kg=shape.link_mass_kg, wheel_mass_kg=shape.wheel_mass_kg,
                               lateral_friction=shape.lateral_friction,
                               rolling_friction_ratio=shape.rolling_friction_ratio,
                               servo_time_constant_s=shape.servo_time_constant_s,
                               joint_torque_limit_nm=shape.joint_torque_limit_nm,
                               joint_speed_limit_rad_s=shape.joint_speed_limit_rad_s) != shape:
            raise ValueError("an episode's robot may change masses, friction and the servo, not the task's sizes")
        c = self.client
        ph = self.task.physics
        p.resetSimulation(physicsClientId=c)
        p.setGravity(0, 0, -ph.gravity_m_s2, physicsClientId=c)
        p.setTimeStep(1.0 / ph.physics_hz, physicsClientId=c)
        # deterministicOverlappingPairs sorts the broadphase pairs: without it the contact
        # order, and so the trajectory, can depend on how the pair cache was filled
        p.setPhysicsEngineParameter(numSolverIterations=ph.solver_iterations, deterministicOverlappingPairs=1,
                                    physicsClientId=c)
        p.loadURDF(pybullet_data.getDataPath() + "/plane.urdf", physicsClientId=c)
        self._build_obstacles()
        x, y = self.layout.start
        yaw = math.radians(self.layout.start_yaw_deg) + start_offset[2]
        self.snake = p.loadURDF(
            robot_mod.urdf_path(shape),
            [x + start_offset[0], y + start_offset[1], robot_mod.spawn_height_m(shape) + 1e-3],
            p.getQuaternionFromEuler([0, 0, yaw]),
            physicsClientId=c,
        )
        names = {p.getJointInfo(self.snake, j, physicsClientId=c)[1].decode(): j
                 for j in range(p.getNumJoints(self.snake, physicsClientId=c))}
        self.joints = [names[f"joint{i}"] for i in range(self.robot.num_joints)]
        # PyBullet link index -> body segment (0 = head, the base; a wheel counts as its segment's)
        self.segment_of = {-1: 0}
        for j in range(p.getNumJoints(self.snake, physicsClientId=c)):
            link_name = p.getJointInfo(self.snake, j, physicsClientId=c)[12].decode()
            found = re.match(r"(?:link|wheel)(\d+)", link_name)
            assert found, f"the URDF template names its links link<k> or wheel<k>, not {link_name}"
            self.segment_of[j] = int(found.group(1))
        if self.robot.link_mass_total_kg != shape.link_mass_total_kg:  # a perturbed mass: the URDF's is the task's
            m = self.robot.link_mass_total_kg
            inertia = robot_mod.box_inertia(m, shape.link_length_m, shape.link_width_m, shape.link_height_m)
            for link in [-1] + self.joints:
                p.changeDynamics(self.snake, link, mass=m, localInertiaDiagonal=[inertia["ixx"], inertia["iyy"],
                                                                                 inertia["izz"]], physicsClientId=c)
        if self.robot.wheel_model == "friction":
            r = self.robot.rolling_friction_ratio
            for link in [-1] + self.joints:
                p.changeDynamics(self.snake, link, lateralFriction=self.robot.lateral_friction,
                                 anisotropicFriction=[r, 1.0, r], physicsClientId=c)
        else:
            for j in (j for name, j in names.items() if name.startswith("wheel")):
                p.setJointMotorControl2(self.snake, j, p.VELOCITY_CONTROL, force=0, physicsClientId=c)
        self.t_s = 0.0
        return self._state({})

    def _build_obstacles(self) -> None:
        c = self.client
        L = self.layout
        shapes, positions, keys = [], [], []
        cyl = p.createCollisionShape(p.GEOM_CYLINDER, radius=L.cylinder_radius_m, height=L.cylinder_height_m, physicsClientId=c)
        for k, (x, y) in enumerate(L.cylinders):
            shapes.append(cyl)
            positions.append((x, y, L.cylinder_height_m / 2))
            keys.append(("cylinder", k))
        beacon = p.createCollisionShape(p.GEOM_CYLINDER, radius=L.goal_radius_m, height=L.goal_height_m, physicsClientId=c)
        shapes.append(beacon)
        positions.append((L.goal[0], L.goal[1], L.goal_height_m / 2))
        keys.append(("beacon", 0))
        # Each wall side is one box: the same inner surface as its row of cubes, without
        # seams for contacts to catch on and without cube-cube pairs in the broadphase.
        h = L.wall_cube_m / 2
        if self.wall_geometry == "cubes":
            cube = p.createCollisionShape(p.GEOM_BOX, halfExtents=[h, h, h], physicsClientId=c)
            for x, y, side in L.wall_cubes():
                shapes.append(cube)
                positions.append((x, y, h))
                keys.append(("wall", side))
        for side, (x0, y0, x1, y1) in enumerate(L.wall_rects() if self.wall_geometry == "boxes" else []):
            shapes.append(p.createCollisionShape(p.GEOM_BOX, halfExtents=[(x1 - x0) / 2, (y1 - y0) / 2, h], physicsClientId=c))
            positions.append(((x0 + x1) / 2, (y0 + y1) / 2, h))
            keys.append(("wall", side))
        # one static rigid body per obstacle: static bodies cost the solver nothing, where
        # the links of one obstacle multibody were integrated every step (+50% per step)
        self.obstacle_keys = {}
        for shape, pos, key in zip(shapes, positions, keys):
            visual = self._visual(key) if self.visuals else -1
            body = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=shape, baseVisualShapeIndex=visual,
                                     basePosition=pos, physicsClientId=c)
            self.obstacle_keys[body] = key

    def _visual(self, key: tuple[str, int]) -> int:
        """The paper's Fig. 2 colours: blue cylinders, white walls, a green beacon."""
        c, L = self.client, self.layout
        kind, index = key
        if kind == "cylinder":
            return p.createVisualShape(p.GEOM_CYLINDER, radius=L.cylinder_radius_m, length=L.cylinder_height_m,
                                       rgbaColor=[0.2, 0.35, 0.85, 1], physicsClientId=c)
        if kind == "beacon":
            return p.createVisualShape(p.GEOM_CYLINDER, radius=L.goal_radius_m, length=L.goal_height_m,
                                       rgbaColor=[0.1, 0.75, 0.2, 1], physicsClientId=c)
        x0, y0, x1, y1 = L.wall_rects()[index]
        return p.createVisualShape(p.GEOM_BOX, halfExtents=[(x1 - x0) / 2, (y1 - y0) / 2, L.wall_cube_m / 2],
                                   rgbaColor=[0.95, 0.95, 0.95, 1], physicsClientId=c)

    # -- stepping -------------------------------------------------------------------------
    def apply_servo_counts(self, counts: list[int]) -> BodyState:
        """Command the joints (int16 counts of the contract) and simulate one control period."""
        c = self.client
        targets = [k * contract.SERVO_LSB_RAD for k in counts]
        kp = 1.0 / (self.task.physics.physics_hz * self.robot.servo_time_constant_s)
        for j, target in zip(self.joints, targets):
            p.setJointMotorControl2(self.snake, j, p.POSITION_CONTROL, targetPosition=target, positionGain=kp,
                                    force=self.robot.joint_torque_limit_nm,
                                    maxVelocity=self.robot.joint_speed_limit_rad_s, physicsClientId=c)
        touched: dict = {}
        snake, keys, segment_of = self.snake, self.obstacle_keys, self.segment_of
        for _ in range(self.task.physics.substeps):
            p.stepSimulation(physicsClientId=c)
            for cp in p.getContactPoints(bodyA=snake, physicsClientId=c):
                key = keys.get(cp[2])
                if key is not None:
                    seg = segment_of[cp[3]]
                    touched[key] = min(seg, touched.get(key, seg))
        self.t_s += self.task.physics.control_period_s
        return self._state(touched)

    def _state(self, touched_by: dict) -> BodyState:
        c = self.client
        pos, orn = p.getBasePositionAndOrientation(self.snake, physicsClientId=c)
        links = p.getLinkStates(self.snake, self.joints, physicsClientId=c)
        pts = [(pos[0], pos[1])] + [(s[0][0], s[0][1]) for s in links]
        n = len(pts)
        centroid = (sum([q[0] for q in pts]) / n, sum([q[1] for q in pts]) / n)
        yaw = p.getEulerFromQuaternion(orn)[2]
        return BodyState((pos[0], pos[1]), yaw, centroid, body_heading(pts), np.array(pts), touched_by)

    def render(self, width: int = 480, height: int = 360) -> "np.ndarray":
        """An off-screen RGB image (TinyRenderer) from above and behind the snake's head."""
        c = self.client
        hx, hy = p.getBasePositionAndOrientation(self.snake, physicsClientId=c)[0][:2]
        view = p.computeViewMatrix(cameraEyePosition=[hx + 0.6, hy - 2.4, 2.6], cameraTargetPosition=[hx, hy + 0.8, 0.0],
                                   cameraUpVector=[0, 0, 1], physicsClientId=c)
        proj = p.computeProjectionMatrixFOV(fov=55, aspect=width / height, nearVal=0.05, farVal=30, physicsClientId=c)
        img = p.getCameraImage(width, height, view, proj, renderer=p.ER_TINY_RENDERER, physicsClientId=c)[2]
        return np.reshape(np.asarray(img, dtype=np.uint8), (height, width, 4))[:, :, :3]

    def joint_states(self) -> tuple[list[float], list[float]]:
        """Joint angles (rad) and applied motor torques (N m)."""
        js = p.getJointStates(self.snake, self.joints, physicsClientId=self.client)
        return [s[0] for s in js], [s[3] for s in js]
