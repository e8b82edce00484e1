"""Stance IK: both soles, the CoM and the base orientation, by damped least squares.

Unknowns: the free-flyer base (6) and the leg joints (12 on a humanoid). Tasks
(``docs/wholebody.md``), stacked into one error ``e(q)`` and Jacobian ``J(q)``:

- each sole frame ``f`` at its target ``M*`` (6-D):
  ``e = log6(M*^-1 M_f(q))``, ``J = Jlog6(M*^-1 M_f) J_f`` (``J_f`` in the local frame);
- the CoM at ``(x, y, h)``: ``e = c(q) - c*``, ``J = J_com``;
- the base upright with the trunk's yaw (3-D): ``e = log3(R*^T R_b(q))``,
  ``J = Jlog3(R*^T R_b) J_b`` (angular rows, local frame).

That is 18 equations for 18 unknowns on a 12-joint biped. Each iteration
solves ``(J^T J + lambda I) dq = -J^T e`` with ``lambda = lambda0 + |e|^2``
(Levenberg-Marquardt damping: quadratic convergence near a regular solution,
bounded steps near the stretched-knee singularity) and integrates ``q`` on the
configuration manifold. Joint limits are *not* enforced: the system is square,
so the solution near the warm start is isolated, and a solution outside the
limits means the sample is infeasible (checked by the caller).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from scipy.linalg import lapack

#: Task names, in the order of :attr:`IKSolution.residuals`.
TASKS = ("left_sole", "right_sole", "com", "base_orientation")


@dataclass(frozen=True)
class IKSettings:
    """Settings of :func:`solve_stance`.

    Attributes:
        tolerance: Stop when every task residual is below this (m or rad).
        max_iterations: Iteration cap.
        damping: ``lambda0``, the constant part of the damping.
        max_step: Largest norm of one update ``dq``; longer steps are scaled down.

    """

    tolerance: float = 1e-9
    max_iterations: int = 50
    damping: float = 1e-12
    max_step: float = 0.5


@dataclass(frozen=True)
class StanceTarget:
    """What the robot must do at one instant.

    Attributes:
        left_sole: Target placement of the left sole frame (``pinocchio.SE3``), world.
        right_sole: Target placement of the right sole frame, world.
        com: Target CoM (x, y, z), world, m.
        base_yaw: Yaw of the base, rad (roll and pitch are 0).

    """

    left_sole: pin.SE3
    right_sole: pin.SE3
    com: np.ndarray
    base_yaw: float


@dataclass(frozen=True)
class IKSolution:
    """Result of :func:`solve_stance`.

    Attributes:
        q: Final configuration.
        residuals: Norm of each task error (``TASKS`` order), m or rad.
        iterations: Iterations done (Jacobian evaluations).
        converged: All residuals below the tolerance.

    """

    q: np.ndarray
    residuals: tuple[float, float, float, float]
    iterations: int
    converged: bool

    @property
    def residual(self) -> float:
        """Largest task residual."""
        return max(self.residuals)


def yaw_rotation(yaw: float) -> np.ndarray:
    """Rotation matrix about the world z axis."""
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def sole_placement(x: float, y: float, z: float, yaw: float) -> pin.SE3:
    """A flat sole placement: position (m) and yaw (rad), no roll or pitch."""
    return pin.SE3(yaw_rotation(yaw), np.array([x, y, z], dtype=float))


def _evaluate(robot, target: StanceTarget, base_rotation: np.ndarray, q: np.ndarray, error: np.ndarray):
    """Kinematics at ``q``, the stacked task error (written into ``error``) and the relative placements."""
    model, data = robot.model, robot.data
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    pin.jacobianCenterOfMass(model, data, False)
    left = target.left_sole.actInv(data.oMf[robot.left_sole])
    right = target.right_sole.actInv(data.oMf[robot.right_sole])
    base = base_rotation.T @ data.oMf[robot.base].rotation
    error[0:6] = pin.log6(left).vector
    error[6:12] = pin.log6(right).vector
    error[12:15] = data.com[0] - target.com
    error[15:18] = pin.log3(base)
    residuals = tuple(math.sqrt(float(part @ part))
                      for part in (error[0:6], error[6:12], error[12:15], error[15:18]))
    return residuals, (left, right, base)


def solve_stance(robot, target: StanceTarget, q0: np.ndarray,
                 settings: IKSettings = IKSettings()) -> IKSolution:
    """Solve the stance IK from a warm start.

    Args:
        robot: A :class:`visiwalk.wholebody.model.RobotModel`.
        target: The sample's targets.
        q0: Warm start (e.g. the previous sample's solution).
        settings: Tolerances and caps.

    Returns:
        The last iterate, its residuals and whether it converged; ``robot.data``
        holds the kinematics (joint and frame placements, CoM) of that iterate.

    """
    model, data = robot.model, robot.data
    base_rotation = yaw_rotation(target.base_yaw)
    q = np.array(q0, dtype=float)
    error = np.empty(18)
    jacobian = np.empty((18, model.nv))
    iterations = 0
    stalled = False
    while True:
        residuals, (left, right, base) = _evaluate(robot, target, base_rotation, q, error)
        converged = max(residuals) <= settings.tolerance
        if converged or stalled or iterations >= settings.max_iterations:
            return IKSolution(q, residuals, iterations, converged)
        np.matmul(pin.Jlog6(left), pin.getFrameJacobian(model, data, robot.left_sole, pin.LOCAL),
                  out=jacobian[0:6])
        np.matmul(pin.Jlog6(right), pin.getFrameJacobian(model, data, robot.right_sole, pin.LOCAL),
                  out=jacobian[6:12])
        jacobian[12:15] = data.Jcom
        np.matmul(pin.Jlog3(base), pin.getFrameJacobian(model, data, robot.base, pin.LOCAL)[3:],
                  out=jacobian[15:18])
        normal = jacobian.T @ jacobian
        normal.flat[:: model.nv + 1] += settings.damping + float(error @ error)
        _, step, info = lapack.dposv(normal, -(jacobian.T @ error))
        if info != 0:  # not positive definite (cannot happen with damping > 0): least squares
            step = np.linalg.lstsq(jacobian, -error, rcond=None)[0]
        length = math.sqrt(float(step @ step))
        if length > settings.max_step:
            step *= settings.max_step / length
        q = pin.integrate(model, q, step)
        iterations += 1
        stalled = length < 1e-14
