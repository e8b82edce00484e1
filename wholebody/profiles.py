"""Robot profiles: a whole-body model plus the walking parameters that go with it.

Three kinds (``docs/wholebody.md``):

- ``biped``: the built-in parametric biped of :mod:`visiwalk.wholebody.urdf`,
  generated from a robot spec (CoM height, feet separation, sole size), no download;
- ``talos``: Talos from the optional ``example-robot-data`` package, found on
  disk at run time (``wholebody/robots/talos.yaml`` names its files and frames);
- any URDF with a small YAML file naming its sole, camera and base frames and
  its reference posture::

      name: my_robot
      urdf: my_robot.urdf                 # relative to the YAML file
      reference_posture: my_robot.srdf#half_sitting   # or {joint: angle_rad, ...}
      frames: {base: base_link, left_sole: l_sole, right_sole: r_sole, camera: camera_optical}
      hip_yaw_joints: [l_hip_yaw, r_hip_yaw]           # optional: first joint of each leg
      walking: {foot_length: 0.22, foot_width: 0.13}   # optional overrides

  ``example-robot-data:<relative path>`` names a file of that package.

A profile supplies the walking parameters with the names of the map's
``robot`` block (:meth:`RobotProfile.walking_values`, :meth:`RobotProfile.robot_spec`):
the sole size and feet separation, the CoM height, the hip-yaw range and rate
(measured on the model in its reference posture unless the YAML overrides them),
so that planning, walking and checking use one robot.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml

from visiwalk.errors import WholeBodyError
from visiwalk.wholebody import robot_data, urdf

#: Profiles known by name.
BUILTIN_PROFILES = ("biped", "talos")

#: Walking values a profile may supply (names of the map's ``robot`` block).
WALKING_NAMES = ("radius", "foot_length", "foot_width", "foot_separation", "step_length_max",
                 "step_period", "com_height", "hip_yaw_min", "hip_yaw_max", "hip_yaw_rate_max",
                 "feet_crossing_max")

ROBOT_DATA_PREFIX = "example-robot-data:"


@dataclass(frozen=True)
class RobotProfile:
    """A robot model and what the walking side needs to know about it.

    Attributes:
        name: Profile name (``biped``, ``talos`` or the YAML's ``name``).
        source: Where the model comes from: ``"built-in"``, ``"example-robot-data"`` or ``"urdf"``.
        urdf_path: The URDF file ("" for the generated biped).
        urdf_text: The URDF document.
        base_frame: Frame of the floating base (the URDF's root link).
        left_sole_frame: Frame at the centre of the left sole, z up.
        right_sole_frame: Frame at the centre of the right sole, z up.
        camera_frame: Camera frame, optical convention (z along the optical axis,
            x right in the image, y down).
        hip_yaw_joints: (left, right) hip-yaw joints; "" = the first joint of each leg.
        reference_posture: (joint, angle in rad) pairs; joints not named are at 0.
        walking: (name, value) pairs given explicitly (override the measured ones).

    """

    name: str
    source: str
    urdf_path: str
    urdf_text: str = dataclasses.field(repr=False)
    base_frame: str
    left_sole_frame: str
    right_sole_frame: str
    camera_frame: str
    hip_yaw_joints: tuple[str, str] = ("", "")
    reference_posture: tuple[tuple[str, float], ...] = ()
    walking: tuple[tuple[str, float], ...] = ()

    def model(self):
        """The loaded :class:`visiwalk.wholebody.model.RobotModel` (built once, cached)."""
        from visiwalk.wholebody.model import load_model

        return load_model(self)

    def walking_values(self) -> dict[str, float]:
        """Walking parameters of this robot, named as in the map's ``robot`` block (SI units).

        ``com_height``, ``foot_separation``, ``hip_yaw_min``, ``hip_yaw_max`` and
        ``hip_yaw_rate_max`` are measured on the model in its reference posture
        (:meth:`visiwalk.wholebody.model.RobotModel.measured_walking_values`);
        explicit values of the profile win.
        """
        values = dict(self.model().measured_walking_values())
        values.update(dict(self.walking))
        return values

    def robot_spec(self, base=None):
        """A :class:`visiwalk.maps.RobotSpec` with this robot's walking values.

        Args:
            base: A spec whose other fields (e.g. ``radius``) and whose explicit
                fields (``base.explicit``, the values a map file gave) are kept;
                the defaults when None.

        Returns:
            ``base`` with every other field the profile supplies replaced.

        """
        from visiwalk.maps.model import RobotSpec

        base = RobotSpec() if base is None else base
        names = {item.name for item in dataclasses.fields(base)}
        kept = set(getattr(base, "explicit", ()))
        changes = {key: value for key, value in self.walking_values().items()
                   if key in names and key not in kept}
        if "profile" in names and not getattr(base, "profile", ""):
            changes["profile"] = self.name
        return dataclasses.replace(base, **changes)


def resolve_robot(spec):
    """A map's robot spec with its profile's walking values filled in.

    ``robot: {profile: talos, radius: 0.35}`` in a map gives a spec with Talos's
    sole, feet separation, CoM height and hip-yaw range and the map's radius;
    values the map gives explicitly win. A spec without a profile is returned
    unchanged. Pass the result to ``WalkingParameters.from_robot`` so that
    planning, walking and ``visiwalk check`` use one robot.

    Raises:
        WholeBodyError: The profile cannot be loaded.

    """
    name = getattr(spec, "profile", "")
    if not name:
        return spec
    return load_profile(name, spec).robot_spec(spec)


def biped_profile(robot=None) -> RobotProfile:
    """The built-in biped sized from a robot spec (or anything with its attribute names).

    Args:
        robot: An object with ``com_height``, ``foot_separation``, ``foot_length``
            and ``foot_width`` (a :class:`visiwalk.maps.RobotSpec`, a
            :class:`visiwalk.pg.parameters.WalkingParameters`, a dict); missing
            ones take the HRP-2 defaults of :class:`visiwalk.wholebody.urdf.BipedSpec`.

    Returns:
        The profile; its walking values repeat the spec's sole size (the other
        values are measured on the generated model).

    """
    values = _spec_values(robot)
    try:
        spec = urdf.BipedSpec(**values)
    except ValueError as error:
        raise WholeBodyError(f"built-in biped: {error}") from error
    posture = tuple(sorted(urdf.reference_posture().items()))
    return RobotProfile(
        name="biped", source="built-in", urdf_path="", urdf_text=urdf.biped_urdf(spec),
        base_frame=urdf.BASE_FRAME, left_sole_frame=urdf.sole_frame("left"),
        right_sole_frame=urdf.sole_frame("right"), camera_frame=urdf.CAMERA_FRAME,
        hip_yaw_joints=(urdf.joint_name("left", "hip_yaw"), urdf.joint_name("right", "hip_yaw")),
        reference_posture=posture,
        walking=(("foot_length", spec.foot_length), ("foot_width", spec.foot_width)),
    )


def _spec_values(robot) -> dict[str, float]:
    """``com_height``, ``foot_separation``, ``foot_length``, ``foot_width`` of a spec-like object."""
    aliases = {"foot_length": ("foot_length", "sole_length"), "foot_width": ("foot_width", "sole_width"),
               "foot_separation": ("foot_separation", "feet_distance"), "com_height": ("com_height",)}
    values = {}
    for name, keys in aliases.items():
        for key in keys:
            value = robot.get(key) if isinstance(robot, dict) else getattr(robot, key, None)
            if value is not None:
                values[name] = float(value)
                break
    return values


def load_profile(name, robot=None) -> RobotProfile:
    """A profile by name (``biped``, ``talos``) or file (a profile YAML, or a URDF next to one).

    Args:
        name: Profile name or path. A ``.urdf`` path needs a YAML of the same
            stem beside it (``robot.urdf`` + ``robot.yaml``).
        robot: The robot spec sizing the built-in biped (ignored otherwise).

    Returns:
        The profile.

    Raises:
        WholeBodyError: Unknown name, missing file or package, bad YAML.

    """
    if isinstance(name, RobotProfile):
        return name
    text = str(name)
    if text == "biped":
        return biped_profile(robot)
    if text in BUILTIN_PROFILES:
        resource = resources.files("visiwalk.wholebody").joinpath(f"robots/{text}.yaml")
        return profile_from_document(yaml.safe_load(resource.read_text()), base_dir=None, source=text)
    path = Path(text)
    if path.suffix.lower() == ".urdf":
        for suffix in (".yaml", ".yml"):
            if path.with_suffix(suffix).is_file():
                path = path.with_suffix(suffix)
                break
        else:
            raise WholeBodyError(f"{text}: a URDF needs a profile YAML beside it "
                                 f"({path.with_suffix('.yaml')}) "
                                 "naming its sole, camera and base frames and reference posture")
    if path.suffix.lower() not in (".yaml", ".yml"):
        raise WholeBodyError(f"unknown robot {text!r}: use {', '.join(BUILTIN_PROFILES)}, "
                             "a profile YAML or a URDF with one")
    if not path.is_file():
        raise WholeBodyError(f"{text}: no such profile file")
    try:
        document = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as error:
        raise WholeBodyError(f"{text}: cannot read the profile ({_first_line(error)})") from error
    return profile_from_document(document, base_dir=path.parent, source=str(path))


def _first_line(error: Exception) -> str:
    return str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__


def _resolve(reference: str, base_dir: Path | None, where: str) -> Path:
    if reference.startswith(ROBOT_DATA_PREFIX):
        return robot_data.robot_file(reference[len(ROBOT_DATA_PREFIX):])
    path = Path(reference)
    if not path.is_absolute() and base_dir is not None:
        path = base_dir / path
    if not path.is_file():
        raise WholeBodyError(f"{where}: no such file {path}")
    return path


def profile_from_document(document, base_dir: Path | None, source: str) -> RobotProfile:
    """A profile from a parsed profile YAML (layout in the module docstring).

    Args:
        document: The parsed YAML.
        base_dir: Folder relative paths are resolved against.
        source: Name used in error messages.

    Raises:
        WholeBodyError: A field is missing or wrong, or a file is missing.

    """
    if not isinstance(document, dict):
        raise WholeBodyError(f"{source}: a profile is a mapping")
    for key in ("name", "urdf", "reference_posture", "frames"):
        if key not in document:
            raise WholeBodyError(f"{source}: $.{key}: required")
    frames = document["frames"]
    if not isinstance(frames, dict) or any(not isinstance(frames.get(key), str)
                                            for key in ("base", "left_sole", "right_sole", "camera")):
        raise WholeBodyError(f"{source}: $.frames: needs base, left_sole, right_sole and camera frame names")
    urdf_path = _resolve(str(document["urdf"]), base_dir, f"{source}: $.urdf")
    posture = _posture(document["reference_posture"], base_dir, source, urdf_path)
    hips = document.get("hip_yaw_joints", ["", ""])
    if not (isinstance(hips, list) and len(hips) == 2 and all(isinstance(item, str) for item in hips)):
        raise WholeBodyError(f"{source}: $.hip_yaw_joints: two joint names [left, right]")
    walking = document.get("walking", {}) or {}
    if not isinstance(walking, dict):
        raise WholeBodyError(f"{source}: $.walking: a mapping of walking values")
    for key, value in walking.items():
        if key not in WALKING_NAMES:
            raise WholeBodyError(f"{source}: $.walking.{key}: unknown (known: {', '.join(WALKING_NAMES)})")
        if not isinstance(value, int | float) or not math.isfinite(value):
            raise WholeBodyError(f"{source}: $.walking.{key}: must be a finite number, got {value!r}")
    kind = "example-robot-data" if str(document["urdf"]).startswith(ROBOT_DATA_PREFIX) else "urdf"
    return RobotProfile(
        name=str(document["name"]), source=kind, urdf_path=str(urdf_path), urdf_text=urdf_path.read_text(),
        base_frame=frames["base"], left_sole_frame=frames["left_sole"], right_sole_frame=frames["right_sole"],
        camera_frame=frames["camera"], hip_yaw_joints=(hips[0], hips[1]), reference_posture=posture,
        walking=tuple(sorted((key, float(value)) for key, value in walking.items())),
    )


def _posture(value, base_dir: Path | None, source: str, urdf_path: Path) -> tuple[tuple[str, float], ...]:
    """Joint angles from ``{joint: rad}`` or ``file.srdf#state``."""
    if isinstance(value, dict):
        try:
            return tuple(sorted((str(key), float(angle)) for key, angle in value.items()))
        except (TypeError, ValueError) as error:
            raise WholeBodyError(f"{source}: $.reference_posture: joint angles in rad ({error})") from error
    if not isinstance(value, str) or "#" not in value:
        raise WholeBodyError(f"{source}: $.reference_posture: a mapping or 'file.srdf#state'")
    file_name, state = value.rsplit("#", 1)
    srdf = _resolve(file_name, base_dir, f"{source}: $.reference_posture")
    return _srdf_state(srdf, state, source)


def _srdf_state(srdf: Path, state: str, source: str) -> tuple[tuple[str, float], ...]:
    """The one-value joints of an SRDF ``group_state`` (multi-value joints such as the root are skipped)."""
    import xml.etree.ElementTree as ElementTree

    try:
        root = ElementTree.parse(srdf).getroot()
    except (OSError, ElementTree.ParseError) as error:
        raise WholeBodyError(f"{source}: {srdf}: cannot read ({_first_line(error)})") from error
    for group_state in root.iter("group_state"):
        if group_state.get("name") == state:
            angles = []
            for joint in group_state.iter("joint"):
                numbers = str(joint.get("value", "")).split()
                if len(numbers) == 1:
                    angles.append((str(joint.get("name")), float(numbers[0])))
            return tuple(sorted(angles))
    raise WholeBodyError(f"{source}: {srdf} has no group_state {state!r}")
