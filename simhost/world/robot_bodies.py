"""The robots' pybullet bodies: an upright cylinder (the discrete robot), a puck (the velocity robot's
`puck` chassis) and Freight's wheeled base (its `freight` chassis). Built by `World` (`engine.py`),
the one gateway to pybullet; the robots ask it for them.

Freight is built as pybullet builds a URDF loaded with `globalScaling` and without
`URDF_USE_INERTIA_FROM_FILE`: the URDF's masses, inertia computed by Bullet from the scaled
collision shapes (`freight.py` for the figures and their provenance). Primitive shapes stand in for
Freight's meshes. No body carries a visual shape: a camera at its centre sees the room.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pybullet as p

from simhost.world.freight import FREIGHT_BASE_COM, FREIGHT_WHEEL_JOINTS, FREIGHT_WHEEL_ORIGIN, IGIBSON_WHEEL_RADIUS

_WHEEL_WIDTH = 0.04  # [m] full-size Freight wheel width (assumed: the URDF's wheel is a mesh)
_CASTER_X = 0.7  # [-] casters at ± this fraction of the footprint radius, front and back
_CASTER_RADIUS = 0.5  # [-] caster sphere radius as a fraction of the wheel radius


@dataclass(frozen=True)
class FreightBody:
    """A Freight base in a world: its body id, the wheel joints by name, and the figures its
    robot needs from the build."""

    body: int
    wheels: dict[str, int]  # joint index by URDF joint name, in the URDF's order
    wheel_radius: float  # [m] the wheels' real (scaled) radius
    rest_z: float  # [m] height of the base's centre of mass standing at rest


def cylinder_body(client: int, radius: float, height: float, mass: float, z: float) -> int:
    """A dynamic upright cylinder (radius, height [m], mass [kg]) with its centre at (0, 0, z) [m]."""
    col = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=height, physicsClientId=client)
    return p.createMultiBody(mass, col, -1, [0, 0, z], physicsClientId=client)


def puck_body(client: int, radius: float, height: float, mass: float, z: float, inertia_z: float) -> int:
    """A frictionless, undamped cylinder with yaw inertia `inertia_z` [kg m²]; a huge roll and
    pitch inertia keeps it upright when it hits things."""
    body = cylinder_body(client, radius, height, mass, z)
    p.changeDynamics(body, -1, lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0,
                     linearDamping=0.0, angularDamping=0.0,
                     localInertiaDiagonal=[1e3, 1e3, inertia_z], physicsClientId=client)
    return body


def freight_body(client: int, *, radius: float, height: float, ground_clearance: float, scale: float,
                 mass: float, wheel_mass: float, caster_mass: float, body_friction: float,
                 wheel_friction: float) -> FreightBody:
    """Freight at geometry `scale`: a base cylinder (footprint `radius`, top at `height`, bottom
    `ground_clearance` [m] off the floor) of `mass` [kg], two wheels of `wheel_mass` on revolute
    joints (joint 0 = r_wheel_joint at −y, 1 = l_wheel_joint at +y, the URDF's order) with
    `wheel_friction`, and two frictionless casters of `caster_mass`, front and back; the base
    rubs walls and furniture with `body_friction`, and never sleeps."""
    r = IGIBSON_WHEEL_RADIUS * scale  # [m] the wheels' real radius
    wx, wy, wz = (v * scale for v in FREIGHT_WHEEL_ORIGIN)
    base_z = r - wz  # [m] base link origin above the floor, standing on its wheels
    shell_h = height - ground_clearance
    shell = p.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=shell_h,
                                   collisionFramePosition=[0, 0, ground_clearance - base_z + shell_h / 2],
                                   physicsClientId=client)
    wheel = p.createCollisionShape(p.GEOM_CYLINDER, radius=r, height=_WHEEL_WIDTH * scale,
                                   collisionFrameOrientation=p.getQuaternionFromEuler([math.pi / 2, 0, 0]),
                                   physicsClientId=client)
    caster_r = _CASTER_RADIUS * r
    caster = p.createCollisionShape(p.GEOM_SPHERE, radius=caster_r, physicsClientId=client)
    caster_x, caster_z = _CASTER_X * radius, caster_r - base_z
    com = [v * scale for v in FREIGHT_BASE_COM]
    body = p.createMultiBody(
        baseMass=mass, baseCollisionShapeIndex=shell, basePosition=[0, 0, base_z],
        baseInertialFramePosition=com,
        linkMasses=[wheel_mass, wheel_mass, caster_mass, caster_mass],
        linkCollisionShapeIndices=[wheel, wheel, caster, caster],
        linkVisualShapeIndices=[-1] * 4,
        linkPositions=[[wx, -wy, wz], [wx, wy, wz], [caster_x, 0, caster_z], [-caster_x, 0, caster_z]],
        linkOrientations=[[0, 0, 0, 1]] * 4,
        linkInertialFramePositions=[[0, 0, 0]] * 4, linkInertialFrameOrientations=[[0, 0, 0, 1]] * 4,
        linkParentIndices=[0] * 4,
        linkJointTypes=[p.JOINT_REVOLUTE, p.JOINT_REVOLUTE, p.JOINT_FIXED, p.JOINT_FIXED],
        linkJointAxis=[[0, 1, 0], [0, 1, 0], [0, 0, 1], [0, 0, 1]],
        physicsClientId=client,
    )
    wheels = {FREIGHT_WHEEL_JOINTS[0]: 0, FREIGHT_WHEEL_JOINTS[1]: 1}
    p.changeDynamics(body, -1, lateralFriction=body_friction,
                     activationState=p.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=client)
    for joint in wheels.values():
        p.changeDynamics(body, joint, lateralFriction=wheel_friction, physicsClientId=client)
    for link in (2, 3):
        p.changeDynamics(body, link, lateralFriction=0.0, spinningFriction=0.0, rollingFriction=0.0,
                         physicsClientId=client)
    return FreightBody(body=body, wheels=wheels, wheel_radius=r, rest_z=base_z + com[2])
