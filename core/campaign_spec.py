"""Campaign files: the specification of a campaign and its expansion into tasks.

A campaign file (YAML or JSON, schema ``schemas/campaign.schema.json``) lists
maps (paths, relative to the file, or shipped example names), queries,
noise levels, seeds and settings to sweep; :func:`load_campaign` validates it
and :func:`expand` turns it into one :class:`Task` per combination.

The task key is a hash of everything the run depends on (map file content,
query, seed, noise, settings, package version): equal keys, equal results.
Running the tasks is :mod:`visiwalk.campaign_engine`; the table and summary
:mod:`visiwalk.campaign_summary`; the whole job :mod:`visiwalk.campaign`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

from visiwalk.errors import InputError

#: Walk settings a campaign may set or sweep (names of ``visiwalk.pipeline.WalkSettings``;
#: ``fov_deg`` is ``fov_half_angle`` in degrees, ``walking.NAME`` a generator parameter).
SETTING_NAMES = ("roadmap_size", "lateral", "lateral_width", "speed", "approach_radius", "fov_deg",
                 "resolution", "solver", "max_duration")
#: Noise kinds (:mod:`visiwalk.pg.noise`); ``none`` is no noise.
NOISE_KINDS = ("none", "tick", "step", "ar1", "slip", "drift")


@dataclass(frozen=True)
class Task:
    """One run of a campaign.

    Attributes:
        index: Position in the campaign's expansion order.
        map_label: The map as the campaign file names it.
        map_path: Resolved map file.
        query: Query name of the map.
        seed: Seed of the roadmap and the noise.
        noise: The noise level as the campaign gives it (kinds and levels, degrees).
        settings: Walk settings of this run (swept and fixed), by campaign name.
        swept: Names of the settings the campaign sweeps (for the summary).
        key: Hash of everything the run depends on.
    """

    index: int
    map_label: str
    map_path: str
    query: str
    seed: int
    noise: dict
    settings: dict
    swept: tuple[str, ...] = ()
    key: str = field(default="")

    def describe(self) -> dict:
        """The task's inputs as row columns."""
        row = {"task": self.key, "map": self.map_label, "query": self.query, "seed": self.seed,
               "noise": noise_label(self.noise)}
        row.update({f"noise_{name}": value for name, value in sorted(self.noise.items())
                    if name != "model"})
        row.update({f"setting_{name}": value for name, value in sorted(self.settings.items())})
        return row

    def walk_settings(self):
        """The :class:`visiwalk.pipeline.WalkSettings` of this run."""
        return walk_settings(self.seed, self.noise, self.settings)


@dataclass(frozen=True)
class Campaign:
    """A campaign file, validated and expanded.

    Attributes:
        name: Campaign name.
        tasks: One task per combination, in expansion order.
        sweeps: Swept dimensions and their values (``noise`` included when it has several levels).
        walks: Write every run's walk JSON.
        source: The campaign file.
    """

    name: str
    tasks: tuple[Task, ...]
    sweeps: dict
    walks: bool
    source: str


def campaign_schema() -> dict:
    """The JSON schema of campaign files."""
    text = resources.files("visiwalk").joinpath("schemas", "campaign.schema.json").read_text()
    return json.loads(text)


def load_campaign(path: str | os.PathLike) -> Campaign:
    """Read, validate and expand a campaign file.

    Raises:
        InputError: The file is missing, not YAML/JSON, breaks the schema,
            names an unknown map or query, or a setting value is invalid.
    """
    import jsonschema
    import yaml

    path = Path(path)
    try:
        text = path.read_text()
    except OSError as error:
        raise InputError(f"{path}: cannot read campaign file ({error.strerror or error})") from None
    try:
        loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
        document = yaml.load(text, Loader=loader)  # noqa: S506 (a safe loader)
    except yaml.YAMLError as error:
        raise InputError(f"{path}: not a YAML/JSON campaign file ({error})") from None
    validator = jsonschema.Draft202012Validator(campaign_schema())
    problems = sorted(validator.iter_errors(document), key=lambda error: list(error.absolute_path))
    if problems:
        first = problems[0]
        where = "/".join(str(part) for part in first.absolute_path) or "(top level)"
        raise InputError(f"{path}: campaign field {where}: {first.message}")
    return expand(document, base=path.parent, source=str(path))


def example_map_path(name: str) -> Path | None:
    """The shipped example map called ``name`` (``maps/examples/<name>.yaml``), or None."""
    folder = Path(str(resources.files("visiwalk.maps").joinpath("examples")))
    candidate = folder / f"{name}.yaml"
    return candidate if candidate.is_file() else None


def _resolve_map(label: str, base: Path) -> Path:
    as_path = Path(label)
    if not as_path.is_absolute():
        as_path = base / as_path
    if as_path.is_file():
        return as_path.resolve()
    example = example_map_path(label)
    if example is not None:
        return example
    raise InputError(f"campaign map {label!r}: no such file and no shipped example of that name")


def expand(document: dict, base: str | os.PathLike = ".", source: str = "<campaign>") -> Campaign:
    """Every combination of a (schema-valid) campaign document as tasks.

    Order: maps, queries, noise levels, settings combinations, seeds (the
    seed varies fastest, so the runs of one setting are adjacent).

    Raises:
        InputError: Unknown map or query, or an invalid setting value.
    """
    from visiwalk import __version__
    from visiwalk.maps.io import load_map

    base = Path(base)
    seeds = document.get("seeds", 1)
    seeds = list(range(seeds)) if isinstance(seeds, int) else [int(seed) for seed in seeds]
    noises = [_noise(level) for level in document.get("noise", [{"model": "none"}])]
    if len({noise_label(noise) for noise in noises}) != len(noises):
        raise InputError(f"{source}: two noise levels are the same")
    fixed = dict(document.get("fixed", {}))
    sweep = {name: list(values) for name, values in document.get("settings", {}).items()}
    overlap = sorted(set(fixed) & set(sweep))
    if overlap:
        raise InputError(f"{source}: settings {', '.join(overlap)} are both fixed and swept")
    names = list(sweep)
    combinations = [dict(zip(names, values, strict=True)) for values in itertools.product(*sweep.values())]
    tasks = []
    for label in document["maps"]:
        map_path = _resolve_map(str(label), base)
        digest = hashlib.sha256(map_path.read_bytes()).hexdigest()
        world = load_map(map_path)
        available = [query.name for query in world.queries if query.reachable]
        queries = document.get("queries") or available
        for query in queries:
            if query not in [candidate.name for candidate in world.queries]:
                raise InputError(f"{source}: map {label!r} has no query {query!r} "
                                 f"(it has {', '.join(q.name for q in world.queries) or 'none'})")
            for noise in noises:
                for combination in combinations:
                    settings = {**fixed, **combination}
                    _check_settings(noise, settings, source)
                    for seed in seeds:
                        identity = {"map": digest, "query": query, "seed": seed, "noise": noise,
                                    "settings": settings, "version": __version__}
                        key = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).hexdigest()[:20]
                        tasks.append(Task(len(tasks), str(label), str(map_path), query, seed, noise,
                                          settings, tuple(names), key))
    keys = [task.key for task in tasks]
    if len(set(keys)) != len(keys):
        raise InputError(f"{source}: the campaign lists the same run twice (repeated values)")
    sweeps = dict(sweep)
    if len(noises) > 1:
        sweeps["noise"] = [noise_label(noise) for noise in noises]
    return Campaign(str(document.get("name", Path(source).stem)), tuple(tasks), sweeps,
                    bool(document.get("walks", False)), source)


def _noise(level: dict) -> dict:
    """A noise level of the campaign file, normalised (``model`` a sorted list of kinds)."""
    model = level.get("model", "tick")
    kinds = [model] if isinstance(model, str) else list(model)
    kinds = sorted({kind for kind in kinds if kind != "none"})
    normal = {"model": kinds}
    for name in ("xy", "yaw_deg", "time_constant", "slip_xy", "slip_yaw_deg", "drift_xy", "drift_yaw_deg"):
        if name in level:
            normal[name] = float(level[name])
    return normal


def noise_label(noise: dict) -> str:
    """The display label of a normalised noise level (``none``, or kinds and non-zero levels)."""
    levels = {name: value for name, value in noise.items() if name != "model" and value}
    if not noise["model"] or not levels:
        return "none"
    return "+".join(noise["model"]) + " " + " ".join(f"{name}={value:g}" for name, value in levels.items())


def walk_settings(seed: int, noise: dict, settings: dict):
    """:class:`visiwalk.pipeline.WalkSettings` from a campaign's noise level and settings.

    Raises:
        InputError: A value out of range (as ``WalkSettings``).
    """
    from visiwalk.walk_settings import WalkSettings

    values = {}
    walking = []
    for name, value in settings.items():
        if name == "fov_deg":
            values["fov_half_angle"] = math.radians(value)
        elif name.startswith("walking."):
            walking.append((name.split(".", 1)[1], float(value)))
        else:
            values[name] = value
    levels = {"noise_xy": noise.get("xy", 0.0), "noise_yaw": math.radians(noise.get("yaw_deg", 0.0)),
              "noise_time_constant": noise.get("time_constant", 1.0),
              "slip_xy": noise.get("slip_xy", 0.0), "slip_yaw": math.radians(noise.get("slip_yaw_deg", 0.0)),
              "drift_xy": noise.get("drift_xy", 0.0),
              "drift_yaw": math.radians(noise.get("drift_yaw_deg", 0.0))}
    return WalkSettings(seed=seed, noise=tuple(noise["model"]), walking=tuple(sorted(walking)),
                        **levels, **values)


def _check_settings(noise: dict, settings: dict, source: str) -> None:
    try:
        walk_settings(0, noise, settings)
    except (TypeError, ValueError, InputError) as error:
        raise InputError(f"{source}: bad settings {settings} with noise {noise_label(noise)}: "
                         f"{error}") from None


__all__ = ["NOISE_KINDS", "SETTING_NAMES", "Campaign", "Task", "campaign_schema", "example_map_path",
           "expand", "load_campaign", "noise_label", "walk_settings"]
