"""Noise of the closed loop: what the robot believes (measurement) and where it really is (process).

Two families, combinable in one :class:`NoiseModel`:

* **measurement** noise corrupts only the *estimate* of the CoM pose the
  references, FOV bounds and goal tests use; the offset ``estimate − true``
  ``(dx, dy, dyaw)`` is

  - :class:`TickNoise`: white Gaussian, drawn afresh at every control tick
    ``T`` (the behaviour of visiwalk 0.1, bit-identical: same generator
    ``numpy.random.default_rng(seed)``, same draw order x, y, yaw);
  - :class:`StepNoise`: white Gaussian drawn at every landing and held for the
    step (a localisation that updates once per step);
  - :class:`CorrelatedNoise`: AR(1), ``e_{k+1} = a e_k + sqrt(1 − a²) σ w_k``
    with ``a = exp(−T / τ)``: stationary standard deviation σ, correlation
    time τ (a filtered localisation drifts slowly instead of jumping);

* **process** noise moves the *true* robot, so the controller must correct
  a real error (the "sliding with the floor" of the paper's motivation):

  - :class:`SlipNoise`: at every landing the robot slides: the landed foot,
    the CoM, the trunk and the footsteps already frozen after it move by one
    Gaussian ``(dx, dy)`` and turn by ``dyaw``;
  - :class:`DriftNoise`: at every tick the true CoM position moves by a
    Gaussian ``(dx, dy)`` (and the trunk yaw by ``dyaw``), the feet stay.

Every component draws from its own seeded stream (``default_rng(seed)`` for
the tick noise, ``default_rng([seed, k])`` with a fixed ``k`` per kind for
the others), so adding a component never changes the draws of another one:
settings that share a seed share their random numbers. The models are
frozen values; :meth:`NoiseModel.start` returns the per-walk
:class:`NoiseProcess` that the simulation asks, at every tick,
:meth:`NoiseProcess.estimate` and :meth:`NoiseProcess.perturb_truth`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from visiwalk.errors import InputError

#: Stream key of each component kind (``default_rng([seed, key])``; tick uses ``default_rng(seed)``).
STREAM_KEYS = {"tick": None, "step": 1, "ar1": 2, "slip": 3, "drift": 4}

#: The kinds that corrupt the estimate and the kinds that move the true robot.
MEASUREMENT_KINDS = ("tick", "step", "ar1")
PROCESS_KINDS = ("slip", "drift")


def _check_sigmas(name: str, sigma_xy: float, sigma_yaw: float) -> None:
    for label, value in (("sigma_xy", sigma_xy), ("sigma_yaw", sigma_yaw)):
        if not (math.isfinite(value) and value >= 0.0):
            raise InputError(f"{name} noise: {label} must be a finite number >= 0, got {value}")


def _gaussian(rng: np.random.Generator, sigma_xy: float, sigma_yaw: float) -> np.ndarray:
    """``(dx, dy, dyaw)``: the draws of ``rng.normal(0, σ)`` for x, y, yaw in this order (visiwalk 0.1's).

    ``normal(0, σ)`` is ``0 + σ z`` of one standard normal ``z``, and
    ``standard_normal(3)`` draws the three ``z`` three scalar calls would: the
    same numbers and the same stream, from one call instead of three.
    """
    z_x, z_y, z_yaw = rng.standard_normal(3).tolist()
    sigma_xy, sigma_yaw = float(sigma_xy), float(sigma_yaw)
    return np.array([0.0 + sigma_xy * z_x, 0.0 + sigma_xy * z_y, 0.0 + sigma_yaw * z_yaw])


@dataclass(frozen=True)
class _Gaussian:
    """Standard deviations of a Gaussian component (m for x and y, rad for the yaw)."""

    sigma_xy: float = 0.0
    sigma_yaw: float = 0.0
    kind = ""

    def __post_init__(self) -> None:
        _check_sigmas(self.kind, self.sigma_xy, self.sigma_yaw)


@dataclass(frozen=True)
class TickNoise(_Gaussian):
    """Measurement noise, white Gaussian, redrawn at every control tick.

    Attributes:
        sigma_xy: Standard deviation of the x and y estimate errors, m.
        sigma_yaw: Standard deviation of the yaw estimate error, rad.
    """

    kind = "tick"

    def draw(self, memory, landed: bool, period: float, rng: np.random.Generator):
        """The offset of this tick and the memory kept for the next (none)."""
        return _gaussian(rng, self.sigma_xy, self.sigma_yaw), None


@dataclass(frozen=True)
class StepNoise(_Gaussian):
    """Measurement noise, white Gaussian, redrawn at every landing and held during the step.

    Attributes:
        sigma_xy: Standard deviation of the x and y estimate errors, m.
        sigma_yaw: Standard deviation of the yaw estimate error, rad.
    """

    kind = "step"

    def draw(self, memory, landed: bool, period: float, rng: np.random.Generator):
        """A fresh offset at a landing (and at the first tick), else the held one."""
        if memory is None or landed:
            memory = _gaussian(rng, self.sigma_xy, self.sigma_yaw)
        return memory, memory


@dataclass(frozen=True)
class CorrelatedNoise(_Gaussian):
    """Measurement noise, AR(1) with stationary standard deviation σ and time constant τ.

    Attributes:
        sigma_xy: Stationary standard deviation of the x and y errors, m.
        sigma_yaw: Stationary standard deviation of the yaw error, rad.
        time_constant: Correlation time τ, s (the autocorrelation after a lag
            ``s`` is ``exp(−s / τ)``).
    """

    time_constant: float = 1.0
    kind = "ar1"

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.time_constant) and self.time_constant > 0.0):
            raise InputError(f"ar1 noise: time_constant must be > 0 s, got {self.time_constant}")

    def draw(self, memory, landed: bool, period: float, rng: np.random.Generator):
        """First tick: a stationary draw; then ``a e + sqrt(1 − a²) σ w``."""
        fresh = _gaussian(rng, self.sigma_xy, self.sigma_yaw)
        if memory is None:
            return fresh, fresh
        a = math.exp(-period / self.time_constant)
        value = a * memory + math.sqrt(1.0 - a * a) * fresh
        return value, value


@dataclass(frozen=True)
class SlipNoise(_Gaussian):
    """Process noise: at every landing the whole robot slides on the floor.

    Attributes:
        sigma_xy: Standard deviation of the slide along x and y, m.
        sigma_yaw: Standard deviation of the turn of the slide, rad.
    """

    kind = "slip"

    def displacement(self, landed: bool, rng: np.random.Generator) -> Displacement | None:
        """A rigid slide of the robot at a landing, None otherwise."""
        if not landed:
            return None
        dx, dy, dyaw = _gaussian(rng, self.sigma_xy, self.sigma_yaw)
        return Displacement(float(dx), float(dy), float(dyaw), feet=True)


@dataclass(frozen=True)
class DriftNoise(_Gaussian):
    """Process noise: at every tick the true CoM is pushed, the feet stay where they are.

    Attributes:
        sigma_xy: Standard deviation of the push along x and y per tick, m.
        sigma_yaw: Standard deviation of the trunk yaw push per tick, rad.
    """

    kind = "drift"

    def displacement(self, landed: bool, rng: np.random.Generator) -> Displacement | None:
        """The push of this tick."""
        dx, dy, dyaw = _gaussian(rng, self.sigma_xy, self.sigma_yaw)
        return Displacement(float(dx), float(dy), float(dyaw), feet=False)


@dataclass(frozen=True)
class Displacement:
    """A move of the true robot, world frame.

    Attributes:
        dx: Translation along x, m.
        dy: Translation along y, m.
        dyaw: Turn of the trunk (and of the moved feet), rad.
        feet: Whether the landed foot and the frozen footsteps after it move
            too (a slide of the whole robot) or only the CoM and trunk (a push).
    """

    dx: float
    dy: float
    dyaw: float
    feet: bool

    def __add__(self, other: Displacement) -> Displacement:
        return Displacement(self.dx + other.dx, self.dy + other.dy, self.dyaw + other.dyaw,
                            self.feet or other.feet)


Component = TickNoise | StepNoise | CorrelatedNoise | SlipNoise | DriftNoise

#: Component class of each kind name (``kind`` attribute).
COMPONENTS = {cls.kind: cls for cls in (TickNoise, StepNoise, CorrelatedNoise, SlipNoise, DriftNoise)}


@dataclass(frozen=True)
class NoiseModel:
    """A combination of noise components (at most one of each kind) and the seed.

    Attributes:
        components: The components; empty means no noise.
        seed: Seed of the random streams.
    """

    components: tuple[Component, ...] = field(default=())
    seed: int = 0

    def __post_init__(self) -> None:
        kinds = [component.kind for component in self.components]
        if len(set(kinds)) != len(kinds):
            raise InputError(f"a noise model takes at most one component of each kind, got {kinds}")
        if not isinstance(self.seed, int | np.integer) or self.seed < 0:
            raise InputError(f"noise seed must be an integer >= 0, got {self.seed!r}")

    @classmethod
    def tick(cls, sigma_xy: float, sigma_yaw: float, seed: int = 0) -> NoiseModel:
        """Today's model: white measurement noise at every tick."""
        return cls((TickNoise(sigma_xy, sigma_yaw),), seed)

    @property
    def kinds(self) -> tuple[str, ...]:
        """The kind names of the components, in order."""
        return tuple(component.kind for component in self.components)

    @property
    def is_noiseless(self) -> bool:
        """True when every standard deviation is zero (the walk is the noiseless one)."""
        return all(c.sigma_xy == 0.0 and c.sigma_yaw == 0.0 for c in self.components)

    def describe(self) -> dict:
        """JSON-ready description: the seed and every component's kind and parameters."""
        items = []
        for component in self.components:
            entry = {"kind": component.kind, "sigma_xy": component.sigma_xy, "sigma_yaw": component.sigma_yaw}
            if isinstance(component, CorrelatedNoise):
                entry["time_constant"] = component.time_constant
            items.append(entry)
        return {"seed": int(self.seed), "components": items}

    def start(self, period: float) -> NoiseProcess:
        """The random process of one walk with control period ``period`` (s)."""
        return NoiseProcess(self, period)


def _stream(kind: str, seed: int) -> np.random.Generator:
    key = STREAM_KEYS[kind]
    return np.random.default_rng(seed if key is None else [seed, key])


class NoiseProcess:
    """The noise of one walk: one random stream and one memory per component.

    The simulation calls, at every control tick, :meth:`perturb_truth` right
    after the true state advanced (``landed`` tells whether a foot touched
    down at this sample) and then :meth:`estimate` for the offset the next
    iteration uses (and once before the first iteration, ``landed`` False).

    Args:
        model: The noise model.
        period: Control period ``T``, s.
    """

    def __init__(self, model: NoiseModel, period: float):
        self.model = model
        self.period = float(period)
        self._measurement = [c for c in model.components if c.kind in MEASUREMENT_KINDS]
        self._process = [c for c in model.components if c.kind in PROCESS_KINDS]
        self._streams = {c.kind: _stream(c.kind, int(model.seed)) for c in model.components}
        self._memory: dict[str, object] = {c.kind: None for c in self._measurement}

    def estimate(self, landed: bool = False) -> np.ndarray:
        """The offset ``estimate − true`` ``(dx, dy, dyaw)`` (m, m, rad) for the coming iteration."""
        offset = np.zeros(3)
        for component in self._measurement:
            value, self._memory[component.kind] = component.draw(
                self._memory[component.kind], landed, self.period, self._streams[component.kind])
            offset = offset + value
        return offset

    def perturb_truth(self, landed: bool = False) -> Displacement | None:
        """The move of the true robot at this tick (None: no process noise or nothing this tick)."""
        total = None
        for component in self._process:
            move = component.displacement(landed, self._streams[component.kind])
            if move is not None:
                total = move if total is None else total + move
        return total


def noise_model(kind: str | tuple[str, ...], *, sigma_xy: float = 0.0, sigma_yaw: float = 0.0,
                time_constant: float = 1.0, slip_xy: float = 0.0, slip_yaw: float = 0.0,
                drift_xy: float = 0.0, drift_yaw: float = 0.0, seed: int = 0) -> NoiseModel:
    """Build a model from kind names and levels (the ``--noise`` options of the CLI).

    Args:
        kind: One kind or several of ``tick``, ``step``, ``ar1``, ``slip``,
            ``drift`` (``"none"`` or empty: no noise).
        sigma_xy: Measurement standard deviation on x, y, m (tick, step, ar1).
        sigma_yaw: Measurement standard deviation on the yaw, rad.
        time_constant: AR(1) time constant, s.
        slip_xy: Slide per landing, standard deviation, m.
        slip_yaw: Turn per landing, standard deviation, rad.
        drift_xy: Push of the true CoM per tick, standard deviation, m.
        drift_yaw: Push of the trunk yaw per tick, standard deviation, rad.
        seed: Seed of the random streams.

    Returns:
        The model.

    Raises:
        InputError: Unknown kind, a kind repeated, or a bad level.
    """
    kinds = (kind,) if isinstance(kind, str) else tuple(kind)
    kinds = tuple(k for k in kinds if k not in ("", "none"))
    components = []
    for name in kinds:
        if name not in COMPONENTS:
            raise InputError(f"unknown noise kind {name!r}; expected one of {', '.join(COMPONENTS)}")
        if name == "tick":
            components.append(TickNoise(sigma_xy, sigma_yaw))
        elif name == "step":
            components.append(StepNoise(sigma_xy, sigma_yaw))
        elif name == "ar1":
            components.append(CorrelatedNoise(sigma_xy, sigma_yaw, time_constant))
        elif name == "slip":
            components.append(SlipNoise(slip_xy, slip_yaw))
        else:
            components.append(DriftNoise(drift_xy, drift_yaw))
    return NoiseModel(tuple(components), seed)


@dataclass(frozen=True)
class LocalizationNoise:
    """Gaussian localisation error on the estimated CoM x, y and yaw, redrawn every tick (visiwalk 0.1).

    Attributes:
        sigma_xy: Standard deviation of x and y, in m (the paper uses 0.2).
        sigma_yaw: Standard deviation of the yaw, in rad (the paper uses 10°).
        seed: Seed of the random generator.
    """

    sigma_xy: float = 0.2
    sigma_yaw: float = math.radians(10.0)
    seed: int = 0

    def __post_init__(self) -> None:
        if not (self.sigma_xy >= 0.0 and self.sigma_yaw >= 0.0):
            raise InputError("localisation noise standard deviations must be >= 0")

    def model(self) -> NoiseModel:
        """The same noise as a :class:`NoiseModel` (the ``tick`` model)."""
        return NoiseModel.tick(self.sigma_xy, self.sigma_yaw, self.seed)
