"""The velocity robot (iGibson Freight × 0.3; docs/model.md, "Robots", §10 V9/V10): a 0.1677 m
footprint, camera at 0.0594 m, physics at 120 Hz, control at 30 Hz. Chassis `freight` (the default,
the authors' robot): Freight's full masses at 0.3 geometry scale on joint-velocity wheel motors driven
through iGibson's conversion; collision = horizontal contact force on the base link in the last
physics substep ≥ 100 N. Chassis `puck`: a 1.894 kg puck (Freight's mass scaled with its size) pushed
by force-limited wheels; collision = mean over the substeps ≥ 2.70 N. Direction = that force's
(pointing away from the obstacle). Optional motor perturbation of both channels (docs/model.md §6
"Motor perturbation", V10). The body carries no visual shape: the camera sits at its centre.

Usage::

    robot = VelocityRobot(world, VelocitySettings(), seed=0)
    robot.reset(x, y, yaw)
    robot.apply(MotorCommand(linear=1.0, angular=0.0))
    state = robot.step()           # one control step (4 physics steps)
    frame = robot.render()
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Literal

import numpy as np

from simhost.world.engine import World
from simhost.world.freight import (
    FREIGHT_BASE_MASS,
    FREIGHT_WHEEL_JOINTS,
    FREIGHT_WHEEL_MASS,
    FREIGHT_WHEEL_MAX_VELOCITY,
    IGIBSON_WHEEL_AXLE,
    IGIBSON_WHEEL_RADIUS,
    NOMINAL_MAX_ANGULAR,
    NOMINAL_MAX_LINEAR,
    PAPER_SCALE,
    PYBULLET_DEFAULT_MOTOR_FORCE,
    wheel_targets,
)
from simhost.world.robot_state import Collision, MotorCommand, RobotState, wrap_heading


FREIGHT_MASS = 70.13  # [kg] Freight's base_link mass, rounded: the reference of the `puck` chassis
FREIGHT_COLLISION_FORCE = 100.0  # [N] the paper's F_c for Freight in iGibson (docs/model.md §10 V9)
FREIGHT_SCALE = PAPER_SCALE  # [-] the paper's scale factor

Drive = Literal["wheel_joints", "wheel_forces"]
CollisionSensor = Literal["last_substep", "substep_mean"]
DRIVES: tuple[Drive, ...] = ("wheel_joints", "wheel_forces")
COLLISION_SENSORS: tuple[CollisionSensor, ...] = ("last_substep", "substep_mean")
VELOCITY_CHASSIS = ("freight", "puck")  # `velocity_chassis`: the authors' Freight, the mass-scaled puck


@dataclass(frozen=True)
class VelocitySettings:
    """The velocity robot (docs/model.md §8, V9, V10). The defaults are the `freight` chassis, the
    robot the paper's authors simulated; `velocity_chassis("puck")` is a puck of Freight's mass scaled with its size.
    Both have the paper's footprint (0.1677 m) and camera (0.0594 m).

    | | freight (`drive="wheel_joints"`) | puck (`drive="wheel_forces"`) |
    |---|---|---|
    | body | Freight at 0.3 geometry scale with Freight's full masses (pybullet's `globalScaling` keeps mass): base 70.1294 kg, wheels 2 × 4.3542 kg, inertia from the scaled shapes | a 1.894 kg puck (70.13 kg × 0.3³) |
    | wheels | joint-velocity motors: iGibson's conversion with the unscaled 0.0613 m radius and 0.372 m axle, clipped at 34.8 rad/s, pybullet's default motor force; traction from friction | external forces ≤ 6.7 N a wheel toward the commanded speed |
    | linear = 1 | 2.133 m/s nominal; the wheels are 0.3 × as big, so about 0.3 × that is driven | 2.133 m/s |
    | angular = 1 | 11.469 rad/s nominal | 11.469 rad/s |
    | collision | base link, last physics substep, ≥ 100 N | mean over the substeps, ≥ 100 N × m / 70.13 kg = 2.70 N |

    `python -m simhost robot-figures` measures both (mass, top speed, turn rate, 0 → v_max): the real
    speeds are its figures, not these.
    Figures and their sources: `simhost/world/freight.py`.
    """

    chassis: str = "freight"  # the build these settings started from (`velocity_chassis`; a label for records)
    drive: Drive = "wheel_joints"
    radius: float = 0.1677 / 2  # [m] footprint diameter 0.1677 m
    height: float = 0.11  # [m] top of the body above the floor (Freight ≈ 0.37 m × 0.3)
    camera_height: float = 0.0594  # [m]
    mass: float = FREIGHT_BASE_MASS  # [kg] the base body (wheel_joints: the wheels and casters come on top)
    max_linear: float = NOMINAL_MAX_LINEAR  # [m/s] speed asked for at linear = 1 (wheel_joints: before the wheel-size mismatch)
    max_angular: float = NOMINAL_MAX_ANGULAR  # [rad/s] turn rate asked for at angular = 1 (counter-clockwise positive)
    # wheel_joints drive: Freight's figures at geometry_scale, iGibson's conversion (freight.py)
    geometry_scale: float = PAPER_SCALE  # [-] wheel radius and placement × this; masses are not scaled
    wheel_mass: float = FREIGHT_WHEEL_MASS  # [kg] each wheel
    command_wheel_radius: float = IGIBSON_WHEEL_RADIUS  # [m] radius the drive converts with
    command_axle: float = IGIBSON_WHEEL_AXLE  # [m] wheel separation the drive converts with
    wheel_max_velocity: float = FREIGHT_WHEEL_MAX_VELOCITY  # [rad/s] joint velocity limit (commands are clipped to it)
    wheel_max_torque: float = PYBULLET_DEFAULT_MOTOR_FORCE  # [N m] motor force limit (iGibson passes none: pybullet's default)
    wheel_friction: float = 0.5  # [-] wheels' lateral friction (pybullet's default for a URDF link); Bullet multiplies it by the floor's (WorldSettings.floor_friction)
    body_friction: float = 0.5  # [-] base against walls and furniture (pybullet's default for a URDF link)
    caster_mass: float = 0.05  # [kg] each of two frictionless caster spheres (front, back) that carry the base
    ground_clearance: float = 0.005  # [m] bottom of the base's collision cylinder above the floor
    # wheel_forces drive: the `puck` chassis
    axle_half: float = 0.372 * PAPER_SCALE / 2  # [m] half the wheel track
    max_wheel_force: float = 6.7  # [N] per wheel (its 0 → v_max: `simhost robot-figures`)
    wheel_grip: float = 1.0  # [-] friction coefficient against sideways slip of the wheels
    # collision sensing (docs/model.md §10 V9)
    collision_sensor: CollisionSensor = "last_substep"  # or "substep_mean": the mean over the control step's substeps
    collision_force: float | None = FREIGHT_COLLISION_FORCE  # [N] F_c; None: 100 N × mass / 70.13 kg
    # motor perturbation (docs/model.md §6 "Motor perturbation", V10), our sign: angular positive = counter-clockwise
    sigma_v: float = 0.0  # [-] σ_v of the lognormal linear-command noise
    bias_v: float = 0.0  # [-] b_v added to the linear command before the noise
    sigma_omega: float = 0.0  # [-] σ_ω of the lognormal angular-command noise
    bias_omega: float = 0.0  # [-] b_ω added to the angular command before the noise, our sign (the authors' b_ω = −this)

    @property
    def wheelbase(self) -> float:
        """[m] the wheel track (what odometry's wheel errors act through)."""
        return 2.0 * self.axle_half

    def __post_init__(self) -> None:
        if self.drive not in DRIVES:
            raise ValueError(f"VelocitySettings.drive: expected one of {DRIVES}, got {self.drive!r}")
        if self.collision_sensor not in COLLISION_SENSORS:
            raise ValueError(f"VelocitySettings.collision_sensor: expected one of {COLLISION_SENSORS}, got {self.collision_sensor!r}")
        positive = ("radius", "height", "camera_height", "mass", "max_linear", "max_angular", "geometry_scale",
                    "wheel_mass", "command_wheel_radius", "command_axle", "wheel_max_velocity", "wheel_max_torque",
                    "caster_mass", "axle_half", "max_wheel_force")
        nonnegative = ("wheel_friction", "body_friction", "ground_clearance", "wheel_grip", "sigma_v", "sigma_omega")
        for name in positive + nonnegative + ("bias_v", "bias_omega"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"VelocitySettings.{name}: expected a finite number, got {v!r}")
            if (name in positive and v <= 0) or (name in nonnegative and v < 0):
                raise ValueError(f"VelocitySettings.{name}: expected {'> 0' if name in positive else '>= 0'}, got {v!r}")
        if self.collision_force is not None and not (math.isfinite(self.collision_force) and self.collision_force > 0):
            raise ValueError(f"VelocitySettings.collision_force: expected a number > 0 or None, got {self.collision_force!r}")
        if self.ground_clearance >= self.height:
            raise ValueError(f"VelocitySettings.ground_clearance: expected < height ({self.height}), got {self.ground_clearance}")

    @property
    def collision_threshold(self) -> float:
        """[N] F_c actually used."""
        if self.collision_force is not None:
            return self.collision_force
        return FREIGHT_COLLISION_FORCE * self.mass / FREIGHT_MASS


def velocity_chassis(name: str, **overrides: object) -> VelocitySettings:
    """The named velocity-robot chassis ("freight": the authors' robot, the default; "puck": the
    project's earlier 1.894 kg puck), with `overrides` replacing fields."""
    if name == "freight":
        base = VelocitySettings()
    elif name == "puck":
        base = VelocitySettings(chassis="puck", drive="wheel_forces", mass=FREIGHT_MASS * FREIGHT_SCALE**3,
                                max_linear=2.133, max_angular=11.469, collision_sensor="substep_mean",
                                collision_force=None)
    else:
        raise ValueError(f"velocity chassis: expected one of {VELOCITY_CHASSIS}, got {name!r}")
    return replace(base, **overrides)  # type: ignore[arg-type]


def perturb_command(value: float, sigma: float, bias: float, rng: np.random.Generator) -> float:
    """docs/model.md §10 V10 on one channel: clip((value + b)·n, −1, 1), n ~ Lognormal(0, σ²).

    One standard normal is drawn per call whatever σ is, so the rng stream does not depend on
    the settings.
    """
    n = math.exp(sigma * float(rng.standard_normal()))
    return min(1.0, max(-1.0, (value + bias) * n))


def sensed_force(forces: list[np.ndarray], sensor: CollisionSensor) -> np.ndarray:
    """The horizontal contact force (2,) [N] a collision sensor reports for one control step,
    from the base's net contact force after each of its physics substeps (docs/model.md §10 V9):
    "last_substep" the last one (the authors' iGibson rule), "substep_mean" their mean."""
    if not forces:
        raise ValueError("sensed_force: expected the forces of at least one substep, got none")
    if sensor == "last_substep":
        return np.asarray(forces[-1], dtype=float)
    if sensor == "substep_mean":
        return np.mean(np.asarray(forces, dtype=float), axis=0)
    raise ValueError(f"collision sensor: expected one of {COLLISION_SENSORS}, got {sensor!r}")


class VelocityRobot:
    """iGibson-like differential-drive robot with inertia; `VelocitySettings` says which.

    drive "wheel_joints" (the freight chassis): a pybullet multibody — a base cylinder carrying Freight's
    base mass, two wheel links on revolute joints (pybullet joint 0 = r_wheel_joint at −y, 1 =
    l_wheel_joint at +y, Freight's URDF order) and two frictionless casters. Each control step
    sets the wheels' velocity motors once (iGibson's conversion, `freight.wheel_targets`), then
    steps physics; acceleration is limited by the wheels' grip, not by the motors. The pose is
    the base's centre of mass (iGibson's `get_position`), 1 mm behind the footprint's centre.

    drive "wheel_forces" (the puck chassis): a frictionless puck; each physics step every wheel asks for
    the force that would bring its ground speed to the commanded one within that step and gets
    at most `max_wheel_force`; the wheels' grip cancels sideways slip up to wheel_grip·m·g.

    Collision (docs/model.md §10 V9): after each physics step the normal forces of the base's contacts
    with bodies other than the floor are summed as vectors (horizontal part, pushing the robot,
    i.e. pointing away from the obstacle). "last_substep": F_h is that sum after the control
    step's last physics step; "substep_mean": its mean over the control step (the impulse
    received per unit time). |F_h| ≥ F_c ⇒ hit, direction atan2(F_h).

    Motor perturbation (docs/model.md §10 V10), per command: linear and angular each get
    `perturb_command` with their own σ and b and their own random stream (the angular stream is
    the one the single-channel robot used, so σ_v = b_v = 0 gives its runs).
    """

    def __init__(self, world: World, settings: VelocitySettings = VelocitySettings(), seed: int = 0) -> None:
        self.world = world
        self.settings = settings
        self._seed(seed)
        self._floor = world.floor_id
        self._wheels: dict[str, int] = {}
        if settings.drive == "wheel_joints":
            self.body = self._build_freight()
        else:
            self.body = self._build_puck()
        world.register_robot(self.body)
        self._command = MotorCommand()
        self._motor = MotorCommand()

    # ------------------------------------------------------------------ interface

    def reset(self, x: float, y: float, yaw: float, seed: int | None = None) -> RobotState:
        """Place the robot at rest at (x, y) [m] facing yaw [rad]; optionally reseed the motor
        noise."""
        if seed is not None:
            self._seed(seed)
        self.world.place(self.body, x, y, self._z, yaw)
        self.world.stop(self.body)
        for joint in self._wheels.values():
            self.world.rest_joint(self.body, joint)
        self._set_wheel_motors({name: 0.0 for name in self._wheels})
        self._command = MotorCommand()
        self._motor = MotorCommand()
        x, y, h = self.pose()
        return RobotState(x, y, h)

    def apply(self, command: MotorCommand) -> None:
        """Set (linear, angular) for the next steps, held until the next apply. Both channels
        are perturbed here, once per command (docs/model.md §10 V10)."""
        s = self.settings
        omega = perturb_command(command.angular, s.sigma_omega, s.bias_omega, self.rng)
        linear = perturb_command(command.linear, s.sigma_v, s.bias_v, self.rng_v)
        self._command = command
        self._motor = MotorCommand(linear=linear, angular=omega)

    def step(self) -> RobotState:
        """One control step = world.substeps physics steps, with the applied command."""
        s = self.settings
        if s.drive == "wheel_joints":
            right, left = wheel_targets(self._motor.linear, self._motor.angular, s.max_linear, s.max_angular,
                                        s.command_wheel_radius, s.command_axle, s.wheel_max_velocity)
            return self.step_wheels({FREIGHT_WHEEL_JOINTS[0]: right, FREIGHT_WHEEL_JOINTS[1]: left})
        x0, y0, h0 = self.pose()
        v_cmd = self._motor.linear * s.max_linear
        w_cmd = self._motor.angular * s.max_angular
        forces = []
        for _ in range(self.world.substeps):
            self._push(v_cmd, w_cmd)
            self.world.step_physics()
            forces.append(self._contact_force())
        return self._state_after((x0, y0, h0), v_cmd, forces)

    def step_wheels(self, targets: dict[str, float]) -> RobotState:
        """One control step with the wheel joints' velocity motors set to `targets` [rad/s] by
        joint name ("r_wheel_joint", "l_wheel_joint"), clipped to ±wheel_max_velocity; what
        `step` does after converting the command (drive "wheel_joints" only)."""
        if not self._wheels:
            raise ValueError(f"step_wheels: the {self.settings.drive!r} drive has no wheel joints")
        if set(targets) != set(self._wheels) or not all(math.isfinite(v) for v in targets.values()):
            raise ValueError(f"step_wheels: expected finite targets for {sorted(self._wheels)}, got {targets!r}")
        s = self.settings
        start = self.pose()
        clipped = {name: min(s.wheel_max_velocity, max(-s.wheel_max_velocity, v)) for name, v in targets.items()}
        self._set_wheel_motors(clipped)
        forces = []
        for _ in range(self.world.substeps):
            self.world.step_physics()
            forces.append(self._contact_force())
        v_cmd = sum(clipped.values()) / 2 * self._wheel_radius  # [m/s] the wheels' no-slip ground speed
        return self._state_after(start, v_cmd, forces)

    def pose(self) -> tuple[float, float, float]:
        """(x [m], y [m], heading [rad])."""
        x, y, _, yaw = self.world.pose_of(self.body)
        return (x, y, wrap_heading(yaw))

    def speeds(self) -> tuple[float, float]:
        """(forward speed [m/s], turn rate [rad/s]) now."""
        lin, ang = self.world.velocity_of(self.body)
        h = self.pose()[2]
        return (lin[0] * math.cos(h) + lin[1] * math.sin(h), ang[2])

    def total_mass(self) -> float:
        """[kg] the masses pybullet simulates: base plus any wheel and caster links."""
        return float(sum(self.world.link_masses(self.body)))

    def base_inertia(self) -> tuple[float, float, float]:
        """[kg m²] the base's principal moments of inertia as pybullet simulates them."""
        return self.world.base_inertia(self.body)

    def camera_pose(self) -> tuple[float, float, float, float]:
        """(x, y, z, yaw) of the camera: [m, m, m, rad]."""
        x, y, h = self.pose()
        return (x, y, self.settings.camera_height, h)

    def render(self, width: int = 64, height: int = 64, fov_deg: float = 90.0) -> np.ndarray:
        """The front camera frame, (height, width, 3) uint8 RGB."""
        return self.world.render(*self.camera_pose(), fov_deg=fov_deg, width=width, height=height)

    def remove(self) -> None:
        """Take the robot's body out of the world (one robot per world is the intended use)."""
        self.world.remove_body(self.body)

    # ------------------------------------------------------------------ building

    def _seed(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)  # angular noise (the single-channel robot's stream)
        self.rng_v = np.random.default_rng([seed, 1])  # linear noise

    def _build_puck(self) -> int:
        s = self.settings
        self._z = s.height / 2 + 1e-3
        self._inertia_z = 0.5 * s.mass * s.radius**2  # [kg m²] solid cylinder about its axis
        return self.world.add_puck(s.radius, s.height, s.mass, self._z, self._inertia_z)

    def _build_freight(self) -> int:
        """Freight at geometry_scale (`robot_bodies.freight_body`): URDF masses, inertia computed by
        Bullet from the scaled collision shapes."""
        s = self.settings
        freight = self.world.add_freight(radius=s.radius, height=s.height, ground_clearance=s.ground_clearance,
                                         scale=s.geometry_scale, mass=s.mass, wheel_mass=s.wheel_mass,
                                         caster_mass=s.caster_mass, body_friction=s.body_friction,
                                         wheel_friction=s.wheel_friction)
        self._wheel_radius = freight.wheel_radius
        self._z = freight.rest_z
        self._wheels = dict(freight.wheels)
        return freight.body

    # ------------------------------------------------------------------ physics

    def _set_wheel_motors(self, targets: dict[str, float]) -> None:
        self.world.set_wheel_velocities(self.body, {joint: targets[name] for name, joint in self._wheels.items()},
                                        self.settings.wheel_max_torque)

    def _state_after(self, start: tuple[float, float, float], v_cmd: float, forces: list[np.ndarray]) -> RobotState:
        """The RobotState after a control step that started at `start` (x, y, heading), asked
        for forward speed `v_cmd` [m/s] and met the base contact forces `forces` (one a substep)."""
        s = self.settings
        force = sensed_force(forces, s.collision_sensor)
        magnitude = float(np.hypot(*force))
        if magnitude >= s.collision_threshold:
            collision = Collision(True, math.atan2(force[1], force[0]), magnitude)
        else:
            collision = Collision(False, 0.0, magnitude)
        x0, y0, h0 = start
        x1, y1, h1 = self.pose()
        dt = self.world.control_dt
        intended = (v_cmd * dt * math.cos(h0), v_cmd * dt * math.sin(h0))
        v, w = self.speeds()
        return RobotState(x1, y1, h1, collision, intended, (x1 - x0, y1 - y0), v, w, self._motor)

    def _push(self, v_cmd: float, w_cmd: float) -> None:
        """wheel_forces drive: this physics step's wheel and grip forces (pybullet clears them
        after a step)."""
        s = self.settings
        dt = self.world.physics_dt
        (x, y, z, h), lin, ang = self.world.motion_of(self.body)
        fx, fy = math.cos(h), math.sin(h)
        v = lin[0] * fx + lin[1] * fy
        v_side = -lin[0] * fy + lin[1] * fx
        w = ang[2]
        # body force and torque that would reach the command in one step, shared by the wheels
        f_need = s.mass * (v_cmd - v) / dt
        t_need = self._inertia_z * (w_cmd - w) / dt
        b = s.axle_half
        f_r = min(s.max_wheel_force, max(-s.max_wheel_force, f_need / 2 + t_need / (2 * b)))
        f_l = min(s.max_wheel_force, max(-s.max_wheel_force, f_need / 2 - t_need / (2 * b)))
        grip = s.wheel_grip * s.mass * self.world.settings.gravity
        f_side = min(grip, max(-grip, -s.mass * v_side / dt))
        f_fwd = f_l + f_r
        force = [f_fwd * fx - f_side * fy, f_fwd * fy + f_side * fx, 0.0]
        self.world.push(self.body, force, [x, y, z])
        self.world.twist(self.body, [0.0, 0.0, (f_r - f_l) * b])

    def _contact_force(self) -> np.ndarray:
        """Net horizontal contact force [N] on the robot's base link from bodies other than the
        floor, after the last physics step: Σ normal force × normal, the normal pointing towards
        the robot (away from the obstacle)."""
        total = np.zeros(2)
        for cp in self.world.contact_points(self.body):
            a, b = cp.body_a, cp.body_b
            mine_is_a = a == self.body
            if (cp.link_a if mine_is_a else cp.link_b) != -1:
                continue  # a wheel or caster, not the base
            if (b if mine_is_a else a) == self._floor:
                continue
            sign = 1.0 if mine_is_a else -1.0  # the normal is on B, pointing towards A
            total += sign * cp.normal_force * np.array([cp.normal_on_b[0], cp.normal_on_b[1]])
        return total
