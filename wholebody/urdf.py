"""The built-in parametric biped, generated as URDF text from a few dimensions.

Every map gets a whole-body model without a download: a pelvis (the free-flyer
base), a fixed trunk with a head camera, and two 6-joint legs (hip yaw, roll,
pitch, knee, ankle pitch, roll) with the joint limits of an HRP-2 class robot.
Geometry (``docs/wholebody.md``):

- the hips sit ``foot_separation / 2`` left and right of the pelvis, so the
  feet are under the hips in the reference posture;
- every vertical length (pelvis to hip, thigh, shank, ankle height, trunk and
  camera heights) is the HRP-2 proportion times one scale factor, chosen so that
  the centre of mass is ``com_height`` above the soles in the reference posture
  (knees bent by ``2 * KNEE_BEND_HALF``); the CoM height is linear in that
  factor, so one evaluation of the unit model gives it exactly;
- the sole frames are at the sole centre under the ankle, x forward, z up; the
  camera frame follows the optical convention (z along the optical axis, x to
  the right of the image, y down), level, in front of the head.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

#: Unscaled vertical dimensions (m) of the HRP-2 proportions used by the biped.
PELVIS_TO_HIP = 0.0
THIGH = 0.30
SHANK = 0.30
ANKLE_HEIGHT = 0.105
TRUNK_COM_HEIGHT = 0.25
CAMERA_HEIGHT = 0.62
CAMERA_FORWARD = 0.10

#: Half of the knee bend of the reference posture, in rad: hip pitch ``-b``,
#: knee ``2 b``, ankle pitch ``-b`` keep the trunk above the ankles.
KNEE_BEND_HALF = 0.45

#: Link masses in kg (HRP-2 class, 58 kg in total).
MASSES = {"pelvis": 10.0, "trunk": 28.0, "hip": 0.5, "hip_roll": 0.01, "thigh": 5.0, "shank": 3.0,
          "ankle": 0.01, "foot": 1.5}
LEG_LINKS = ("hip", "hip_roll", "thigh", "shank", "ankle", "foot")

#: Joint limits (lower, upper) in rad of the *left* leg, HRP-2 class; the right leg
#: mirrors yaw and roll. The hip-yaw range is the pattern generator's default
#: window ``hip_yaw_min``/``hip_yaw_max``.
LEFT_LIMITS = {
    "hip_yaw": (math.radians(-30.0), math.radians(45.0)),
    "hip_roll": (math.radians(-20.0), math.radians(35.0)),
    "hip_pitch": (math.radians(-125.0), math.radians(42.0)),
    "knee": (math.radians(-2.0), math.radians(150.0)),
    "ankle_pitch": (math.radians(-75.0), math.radians(42.0)),
    "ankle_roll": (math.radians(-35.0), math.radians(20.0)),
}
MIRRORED = ("hip_yaw", "hip_roll", "ankle_roll")

#: Velocity limit of every leg joint, rad/s (HRP-2 class actuators).
VELOCITY_LIMIT = 4.0
EFFORT_LIMIT = 300.0

LEG_JOINTS = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
AXES = {"hip_yaw": "0 0 1", "hip_roll": "1 0 0", "hip_pitch": "0 1 0", "knee": "0 1 0",
        "ankle_pitch": "0 1 0", "ankle_roll": "1 0 0"}

BASE_FRAME = "pelvis"
CAMERA_FRAME = "camera_optical_frame"


def sole_frame(side: str) -> str:
    """Name of the sole frame of a side (``"left"`` or ``"right"``)."""
    return f"{side}_sole"


def joint_name(side: str, joint: str) -> str:
    """Name of a leg joint, e.g. ``joint_name("left", "knee") == "left_knee"``."""
    return f"{side}_{joint}"


@dataclass(frozen=True)
class BipedSpec:
    """Dimensions of the built-in biped (SI units).

    Attributes:
        com_height: CoM height above the soles in the reference posture, m.
        foot_separation: Lateral distance between the sole centres (and the hips), m.
        foot_length: Sole length, m (the foot box; kinematics do not depend on it).
        foot_width: Sole width, m.
        name: Robot name written into the URDF.

    """

    com_height: float = 0.814
    foot_separation: float = 0.2
    foot_length: float = 0.2172
    foot_width: float = 0.138
    name: str = "visiwalk_biped"

    def __post_init__(self) -> None:
        for field in ("com_height", "foot_separation", "foot_length", "foot_width"):
            value = float(getattr(self, field))
            if not (math.isfinite(value) and value > 0.0):
                raise ValueError(f"BipedSpec.{field} must be a positive finite number, got {value}")
            object.__setattr__(self, field, value)


def reference_posture() -> dict[str, float]:
    """Leg joint angles of the reference posture (rad), both legs."""
    posture = {}
    for side in ("left", "right"):
        posture[joint_name(side, "hip_pitch")] = -KNEE_BEND_HALF
        posture[joint_name(side, "knee")] = 2.0 * KNEE_BEND_HALF
        posture[joint_name(side, "ankle_pitch")] = -KNEE_BEND_HALF
    return posture


def unit_com_height() -> float:
    """CoM height above the soles (m) of the scale-1 biped in the reference posture.

    Closed form of the planar chain: every link's CoM height is a sum of
    ``length * cos(angle)`` terms (the hips, feet and trunk are above their
    joints), weighted by the link masses.
    """
    b = KNEE_BEND_HALF
    ankle = ANKLE_HEIGHT
    knee = ankle + SHANK * math.cos(b)
    hip = knee + THIGH * math.cos(b)
    pelvis = hip + PELVIS_TO_HIP
    heights = {
        "pelvis": pelvis, "trunk": pelvis + TRUNK_COM_HEIGHT, "hip": hip, "hip_roll": hip,
        "thigh": hip - 0.5 * THIGH * math.cos(b), "shank": knee - 0.5 * SHANK * math.cos(b),
        "ankle": ankle, "foot": 0.5 * ankle,
    }
    total = sum(MASSES[name] * (2 if name in LEG_LINKS else 1) for name in MASSES)
    moment = sum(MASSES[name] * heights[name] * (2 if name in LEG_LINKS else 1) for name in MASSES)
    return moment / total


def scale_for(spec: BipedSpec) -> float:
    """Factor on the vertical HRP-2 proportions giving ``spec.com_height``."""
    return spec.com_height / unit_com_height()


def _inertial(mass: float, com_z: float, size: tuple[float, float, float]) -> str:
    """A box inertia at ``(0, 0, com_z)``."""
    a, b, c = size
    ixx = mass * (b * b + c * c) / 12.0
    iyy = mass * (a * a + c * c) / 12.0
    izz = mass * (a * a + b * b) / 12.0
    return (f'<inertial><origin xyz="0 0 {com_z:.12g}" rpy="0 0 0"/><mass value="{mass:.12g}"/>'
            f'<inertia ixx="{ixx:.12g}" ixy="0" ixz="0" iyy="{iyy:.12g}" iyz="0" izz="{izz:.12g}"/>'
            '</inertial>')


def _link(name: str, inertial: str = "") -> str:
    return f'  <link name="{name}">{inertial}</link>'


def _fixed(name: str, parent: str, child: str, xyz: str, rpy: str = "0 0 0") -> str:
    return (f'  <joint name="{name}" type="fixed"><parent link="{parent}"/><child link="{child}"/>'
            f'<origin xyz="{xyz}" rpy="{rpy}"/></joint>')


def biped_urdf(spec: BipedSpec) -> str:
    """URDF text of the biped of ``spec`` (links, joints, sole and camera frames).

    Args:
        spec: The dimensions.

    Returns:
        A URDF document; load it with ``pinocchio.buildModelFromXML`` and a
        free-flyer root joint.

    """
    s = scale_for(spec)
    half = spec.foot_separation / 2.0
    thigh, shank, ankle = s * THIGH, s * SHANK, s * ANKLE_HEIGHT
    lines = ['<?xml version="1.0"?>', f'<robot name="{spec.name}">']
    lines.append(_link(BASE_FRAME, _inertial(MASSES["pelvis"], 0.0, (0.2, 2 * half + 0.1, 0.1 * s))))
    lines.append(_link("trunk", _inertial(MASSES["trunk"], s * TRUNK_COM_HEIGHT, (0.25, 0.4, 0.5 * s))))
    lines.append(_fixed("trunk_joint", BASE_FRAME, "trunk", "0 0 0"))
    lines.append(_link("head"))
    lines.append(_fixed("head_joint", "trunk", "head", f"0 0 {s * (CAMERA_HEIGHT - 0.05):.12g}"))
    lines.append(_link(CAMERA_FRAME))
    # optical convention: z forward, x right, y down = Rz(-pi/2) Rx(-pi/2) in the head frame
    lines.append(_fixed("camera_joint", "head", CAMERA_FRAME, f"{s * CAMERA_FORWARD:.12g} 0 {s * 0.05:.12g}",
                        rpy=f"{-math.pi / 2:.12g} 0 {-math.pi / 2:.12g}"))
    for side, sign in (("left", 1.0), ("right", -1.0)):
        parent = BASE_FRAME
        origins = {"hip_yaw": f"0 {sign * half:.12g} {-s * PELVIS_TO_HIP:.12g}", "hip_roll": "0 0 0",
                   "hip_pitch": "0 0 0", "knee": f"0 0 {-thigh:.12g}", "ankle_pitch": f"0 0 {-shank:.12g}",
                   "ankle_roll": "0 0 0"}
        inertials = {
            "hip_yaw": _inertial(MASSES["hip"], 0.0, (0.08, 0.08, 0.08)),
            "hip_roll": _inertial(MASSES["hip_roll"], 0.0, (0.02, 0.02, 0.02)),
            "hip_pitch": _inertial(MASSES["thigh"], -thigh / 2, (0.1, 0.1, thigh)),
            "knee": _inertial(MASSES["shank"], -shank / 2, (0.08, 0.08, shank)),
            "ankle_pitch": _inertial(MASSES["ankle"], 0.0, (0.02, 0.02, 0.02)),
            "ankle_roll": _inertial(MASSES["foot"], -ankle / 2,
                                    (spec.foot_length, spec.foot_width, ankle)),
        }
        for joint in LEG_JOINTS:
            lower, upper = LEFT_LIMITS[joint]
            if sign < 0 and joint in MIRRORED:
                lower, upper = -upper, -lower
            name = joint_name(side, joint)
            link = f"{name}_link"
            lines.append(_link(link, inertials[joint]))
            lines.append(
                f'  <joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{link}"/>'
                f'<origin xyz="{origins[joint]}" rpy="0 0 0"/><axis xyz="{AXES[joint]}"/>'
                f'<limit lower="{lower:.12g}" upper="{upper:.12g}" velocity="{VELOCITY_LIMIT:g}" '
                f'effort="{EFFORT_LIMIT:g}"/></joint>')
            parent = link
        lines.append(_link(sole_frame(side)))
        lines.append(_fixed(f"{side}_sole_joint", parent, sole_frame(side), f"0 0 {-ankle:.12g}"))
    lines.append("</robot>")
    return "\n".join(lines) + "\n"
