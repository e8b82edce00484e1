"""The camera of the whole-body model against the landmark, in 3-D.

The camera frame follows the optical convention: z along the optical axis,
x to the right of the image, y down. With ``d = R_c^T (p_L - p_c)`` the
landmark in the camera frame (``docs/wholebody.md``):

- horizontal angle (azimuth) ``atan2(d_x, d_z)`` (positive to the right), vertical
  angle (elevation) ``atan2(d_y, sqrt(d_x^2 + d_z^2))`` (positive down; it stays in
  [-90°, 90°] when the landmark is behind the camera), angle to the optical axis
  ``acos(d_z / |d|)``;
- in view when ``d_z > 0``, ``|d_x / d_z| <= tan(h)`` and ``|d_y / d_z| <= tan(v)``
  for the horizontal and vertical half-angles ``h``, ``v`` (a pinhole camera).

The horizontal half-angle is the map sensor's ``fov_half_angle``. Maps give no
vertical FOV by default: :func:`default_vertical_half_angle` assumes a 4:3
image, ``tan(v) = 3/4 tan(h)`` (36.87° for the 45° of the shipped maps).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Image aspect ratio (height / width) behind the default vertical FOV.
DEFAULT_ASPECT = 3.0 / 4.0


def default_vertical_half_angle(horizontal_half_angle: float) -> float:
    """Vertical half-FOV (rad) of a 4:3 pinhole camera with the given horizontal half-FOV."""
    return math.atan(DEFAULT_ASPECT * math.tan(horizontal_half_angle))


@dataclass(frozen=True)
class CameraView:
    """Where the landmark is in the image at one sample (angles in rad).

    Attributes:
        horizontal: Azimuth of the landmark, right of the optical axis.
        vertical: Elevation of the landmark below the camera's x-z plane.
        off_axis: Angle between the optical axis and the line of sight.
        in_view: Inside the horizontal and vertical FOV, in front of the camera.

    """

    horizontal: float
    vertical: float
    off_axis: float
    in_view: bool


def view_of(camera_rotation: np.ndarray, camera_position: np.ndarray, landmark: np.ndarray,
            horizontal_half_angle: float, vertical_half_angle: float) -> CameraView:
    """The landmark seen from a camera placement.

    Args:
        camera_rotation: World rotation of the camera frame (3×3).
        camera_position: World position of the camera frame, m.
        landmark: Landmark position (x, y, z), world, m.
        horizontal_half_angle: Half of the horizontal FOV, rad.
        vertical_half_angle: Half of the vertical FOV, rad.

    """
    d = np.asarray(camera_rotation).T @ (np.asarray(landmark, dtype=float) - np.asarray(camera_position))
    norm = float(np.linalg.norm(d))
    off_axis = math.acos(max(-1.0, min(1.0, d[2] / norm))) if norm > 0 else 0.0
    horizontal = math.atan2(d[0], d[2])
    vertical = math.atan2(d[1], math.hypot(d[0], d[2]))
    in_view = bool(d[2] > 0 and abs(d[0]) <= math.tan(horizontal_half_angle) * d[2]
                   and abs(d[1]) <= math.tan(vertical_half_angle) * d[2])
    return CameraView(horizontal, vertical, off_axis, in_view)
