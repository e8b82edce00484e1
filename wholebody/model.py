"""A profile's URDF loaded into pinocchio: free-flyer base, the legs free, the rest locked.

The joints on the paths from the base to the two sole frames are the unknowns
of the feasibility IK; every other joint (arms, head, torso) is locked at the
reference posture with ``pinocchio.buildReducedModel``. Frames of locked parts
(the camera) stay in the reduced model, attached to the joint that carries them.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from visiwalk.errors import WholeBodyError


@dataclass(frozen=True)
class JointInfo:
    """One free joint of the reduced model.

    Attributes:
        name: Joint name.
        index_q: Index of its coordinate in the configuration vector.
        lower: Lower position limit, rad.
        upper: Upper position limit, rad.
        velocity: Velocity limit, rad/s.

    """

    name: str
    index_q: int
    lower: float
    upper: float
    velocity: float


class RobotModel:
    """A pinocchio model of a profile, ready for :mod:`visiwalk.wholebody.ik`.

    Attributes:
        profile: The :class:`visiwalk.wholebody.profiles.RobotProfile`.
        model: Reduced pinocchio model (free flyer + leg joints).
        data: Its pinocchio data (the IK's workspace; one model, one thread).
        joints: The free leg joints, in configuration order.
        left_sole, right_sole, camera, base: Frame ids in ``model``.
        q_reference: Reference configuration, soles on z = 0, CoM above the origin.
        left_hip_yaw_sign: +1 when the left hip-yaw angle is (left foot yaw − base
            yaw), −1 when the joint axis points down.
        left_hip_yaw: The :class:`JointInfo` of the left hip yaw.

    """

    def __init__(self, profile) -> None:
        self.profile = profile
        try:
            full = pin.buildModelFromXML(profile.urdf_text, pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as error:
            where = profile.urdf_path or profile.name
            raise WholeBodyError(f"robot {profile.name}: cannot load {where} ({error})") from error
        frame_ids = {}
        for key in ("base_frame", "left_sole_frame", "right_sole_frame", "camera_frame"):
            name = getattr(profile, key)
            if not full.existFrame(name):
                raise WholeBodyError(f"robot {profile.name}: no frame {name!r} ({key}) in the URDF")
            frame_ids[key] = full.getFrameId(name)
        if full.frames[frame_ids["base_frame"]].parentJoint != 1:
            raise WholeBodyError(f"robot {profile.name}: the base frame {profile.base_frame!r} is not on the "
                                 "URDF's root link")
        leg_joints = set()
        for key in ("left_sole_frame", "right_sole_frame"):
            leg_joints.update(int(j) for j in full.supports[full.frames[frame_ids[key]].parentJoint] if j > 1)
        for joint_id in leg_joints:
            if full.joints[joint_id].nq != 1:
                raise WholeBodyError(f"robot {profile.name}: leg joint {full.names[joint_id]} is not a "
                                     "one-degree-of-freedom joint")
        q_full = pin.neutral(full)
        for name, angle in profile.reference_posture:
            if full.existJointName(name):
                joint = full.joints[full.getJointId(name)]
                if joint.nq == 1:
                    q_full[joint.idx_q] = angle
        locked = [joint_id for joint_id in range(2, full.njoints) if joint_id not in leg_joints]
        self.model = pin.buildReducedModel(full, locked, q_full) if locked else full
        self.data = self.model.createData()
        model = self.model
        self.left_sole = model.getFrameId(profile.left_sole_frame)
        self.right_sole = model.getFrameId(profile.right_sole_frame)
        self.camera = model.getFrameId(profile.camera_frame)
        self.base = model.getFrameId(profile.base_frame)
        self.joints = tuple(
            JointInfo(model.names[j], int(model.joints[j].idx_q),
                      float(model.lowerPositionLimit[model.joints[j].idx_q]),
                      float(model.upperPositionLimit[model.joints[j].idx_q]),
                      float(model.velocityLimit[model.joints[j].idx_v]))
            for j in range(2, model.njoints)
        )
        q = pin.neutral(model)
        for info in self.joints:
            q[info.index_q] = q_full[full.joints[full.getJointId(info.name)].idx_q]
        self.q_reference = self._placed_on_floor(q)
        self.left_hip_yaw, self.right_hip_yaw = self._hip_yaw_joints()
        self.left_hip_yaw_sign = self._yaw_sign(self.left_hip_yaw)

    # ------------------------------------------------------------ helpers
    @property
    def dof(self) -> int:
        """Degrees of freedom of the reduced model (6 for the base + the leg joints)."""
        return int(self.model.nv)

    @functools.cached_property
    def lower(self) -> np.ndarray:
        """Lower limits of :attr:`joints`, rad."""
        return np.array([info.lower for info in self.joints])

    @functools.cached_property
    def upper(self) -> np.ndarray:
        """Upper limits of :attr:`joints`, rad."""
        return np.array([info.upper for info in self.joints])

    @functools.cached_property
    def joint_indices(self) -> np.ndarray:
        """Configuration indices of :attr:`joints`."""
        return np.array([info.index_q for info in self.joints], dtype=int)

    def frame_placement(self, q: np.ndarray, frame: int) -> pin.SE3:
        """World placement of a frame at configuration ``q``."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[frame].copy()

    def com(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass at ``q``, world frame, m."""
        return pin.centerOfMass(self.model, self.data, q).copy()

    def _placed_on_floor(self, q: np.ndarray) -> np.ndarray:
        """``q`` with the base shifted so the soles are on z = 0 and the CoM above (0, 0)."""
        pin.framesForwardKinematics(self.model, self.data, q)
        placements = self.data.oMf
        sole_z = 0.5 * (placements[self.left_sole].translation[2]
                        + placements[self.right_sole].translation[2])
        com = pin.centerOfMass(self.model, self.data, q)
        q = q.copy()
        q[0] -= com[0]
        q[1] -= com[1]
        q[2] -= sole_z
        return q

    def _hip_yaw_joints(self) -> tuple[JointInfo, JointInfo]:
        by_name = {info.name: info for info in self.joints}
        chosen = []
        for side, name in zip(("left", "right"), self.profile.hip_yaw_joints, strict=True):
            if name:
                if name not in by_name:
                    raise WholeBodyError(f"robot {self.profile.name}: hip-yaw joint {name!r} "
                                         "is not a leg joint")
                chosen.append(by_name[name])
                continue
            sole = self.left_sole if side == "left" else self.right_sole
            chain = [int(j) for j in self.model.supports[self.model.frames[sole].parentJoint] if j > 1]
            chosen.append(by_name[self.model.names[chain[0]]])
        return chosen[0], chosen[1]

    def _yaw_sign(self, info: JointInfo) -> float:
        """Sign relating the joint angle to the yaw of the foot relative to the base (reference posture)."""
        joint_id = self.model.getJointId(info.name)
        pin.computeJointJacobians(self.model, self.data, self.q_reference)
        jacobian = pin.getJointJacobian(self.model, self.data, joint_id, pin.LOCAL_WORLD_ALIGNED)
        column = jacobian[:, self.model.joints[joint_id].idx_v]
        if abs(column[5]) < 0.9:
            raise WholeBodyError(f"robot {self.profile.name}: hip-yaw joint {info.name} does not turn about "
                                 "the vertical in the reference posture")
        return 1.0 if column[5] > 0 else -1.0

    def measured_walking_values(self) -> dict[str, float]:
        """Walking values measured in the reference posture (map ``robot`` names, SI units).

        ``com_height``: CoM height above the soles; ``foot_separation``: lateral
        distance between the sole centres in the base frame; ``hip_yaw_min`` /
        ``hip_yaw_max``: the left hip-yaw range as (left foot yaw − trunk yaw);
        ``hip_yaw_rate_max``: its velocity limit.
        """
        q = self.q_reference
        pin.framesForwardKinematics(self.model, self.data, q)
        left = self.data.oMf[self.left_sole].translation
        right = self.data.oMf[self.right_sole].translation
        base = self.data.oMf[self.base]
        lateral = base.rotation.T @ (left - right)
        com = pin.centerOfMass(self.model, self.data, q)
        lower, upper = self.left_hip_yaw.lower, self.left_hip_yaw.upper
        if self.left_hip_yaw_sign < 0:
            lower, upper = -upper, -lower
        return {
            "com_height": float(com[2] - 0.5 * (left[2] + right[2])),
            "foot_separation": float(abs(lateral[1])),
            "hip_yaw_min": float(lower),
            "hip_yaw_max": float(upper),
            "hip_yaw_rate_max": float(self.left_hip_yaw.velocity),
        }


@functools.lru_cache(maxsize=8)
def load_model(profile) -> RobotModel:
    """The :class:`RobotModel` of a profile, built once per profile value."""
    return RobotModel(profile)
