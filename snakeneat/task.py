"""The task configuration: every constant of the simulation, the gait and the fitness.

One frozen dataclass per TOML table of ``snakeneat/presets/paper.toml``. A user's file is read
on top of a preset (``paper``, or the one its top-level ``extends = "NAME"`` names: a preset
states only what it changes from the one it extends), and any key that is not a field is an
error, named, on one line.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from pathlib import Path
from typing import Any

from snakeneat import contract

PRESETS_DIR = Path(__file__).parent / "presets"
START_JITTER = (0.02, 2.0)  # metres, degrees: the evaluation's jittered starts (uniform, each axis)


class ConfigError(ValueError):
    """A task configuration file or value is wrong; the message names what."""


@dataclasses.dataclass(frozen=True)
class Physics:
    physics_hz: int
    solver_iterations: int
    control_period_s: float
    routing_step_s: float
    gravity_m_s2: float

    @property
    def substeps(self) -> int:
        return round(self.physics_hz * self.control_period_s)


@dataclasses.dataclass(frozen=True)
class Lidar:
    max_range_m: float
    mount_height_m: float
    backend: str

    @property
    def max_range_mm(self) -> int:
        return round(self.max_range_m * contract.MM_PER_M)


@dataclasses.dataclass(frozen=True)
class Gait:
    alpha_rad: float
    delta_rad: float
    offset_joints: str
    offset_scale: float


@dataclasses.dataclass(frozen=True)
class Mapping:
    a: float
    b: float
    tau: float
    phi0_slew: float = 0.0  # largest change of phi0 per control step, rad; 0 = no limit


INPUT_SETS = ("paper", "nav")


@dataclasses.dataclass(frozen=True)
class Inputs:
    """What the network reads (docs/ARCHITECTURE.md, "Controller input sets").

    ``paper``: the 120 used rays as proximities. ``nav``: ``sectors`` sectors of the used
    rays turned into the body frame (the minimum range of each, as a proximity), the sine and
    cosine of the goal's bearing relative to the body heading, and the goal's distance over
    ``goal_range_m`` (capped at 1). A sector's proximity is ``1 - min(range, sector_range_m) /
    sector_range_m``: below the LiDAR's range, it spends the input's span on the obstacles
    near enough to hit. Tasks stored before this section existed are ``paper``; before
    ``sector_range_m`` existed, 5 m (the LiDAR's range).
    """

    set: str = "paper"
    sectors: int = 24
    goal_range_m: float = 5.0
    sector_range_m: float = 5.0

    @property
    def sector_range_mm(self) -> int:
        return round(self.sector_range_m * contract.MM_PER_M)

    @property
    def goal_range_mm(self) -> int:
        return round(self.goal_range_m * contract.MM_PER_M)


@dataclasses.dataclass(frozen=True)
class HeadAngle:
    max_deg: float
    override_phi0: float

    @property
    def max_rad(self) -> float:
        return math.radians(self.max_deg)


@dataclasses.dataclass(frozen=True)
class Fitness:
    beta_p: float
    epsilon_m: float
    beta_c: float
    x_min_m: float
    x_max_m: float
    gamma: float
    lambda_live: float
    goal_bonus: float


@dataclasses.dataclass(frozen=True)
class Episode:
    goal_radius_train_m: float
    goal_radius_eval_m: float
    max_collisions: int
    max_steps: int
    no_progress_window_steps: int
    no_progress_min_m: float


@dataclasses.dataclass(frozen=True)
class Collision:
    separation_s: float


WHEEL_MODELS = ("friction", "rolling")


@dataclasses.dataclass(frozen=True)
class Robot:
    """The snake's physical constants (paper Table I plus the choices it leaves open), the
    ``[robot]`` section: a user states their own robot here. The joint count (8) and the
    joints' range (+-45 degrees) are the deployment contract's, not keys (snakeneat/contract.py).

    Wheel model: ``friction`` (a passive wheel rolls freely along the link and grips across
    it: anisotropic friction on the link's contact, the wheels' mass added to the link) or
    ``rolling`` (two free-spinning wheel links per body link, with real contact). The defaults
    are the values every task stored before this section existed ran with.
    """

    link_length_m: float = 0.100
    link_width_m: float = 0.050
    link_height_m: float = 0.050
    link_mass_kg: float = 0.300
    wheel_radius_m: float = 0.030
    wheel_width_m: float = 0.010
    wheel_mass_kg: float = 0.010
    joint_torque_limit_nm: float = 1.5
    joint_speed_limit_rad_s: float = 6.0
    servo_time_constant_s: float = 240.0 ** -1 / 0.1
    wheel_model: str = "friction"
    lateral_friction: float = 1.0
    rolling_friction_ratio: float = 0.02

    @property
    def num_joints(self) -> int:
        return contract.NUM_JOINTS

    @property
    def num_links(self) -> int:
        return self.num_joints + 1

    @property
    def joint_limit_rad(self) -> float:
        return contract.JOINT_LIMIT_RAD

    @property
    def joint_limit_deg(self) -> float:
        return math.degrees(self.joint_limit_rad)

    @property
    def link_mass_total_kg(self) -> float:
        """A body link's mass as simulated: with the friction model, its two wheels' too."""
        return self.link_mass_kg + (2 * self.wheel_mass_kg if self.wheel_model == "friction" else 0.0)


@dataclasses.dataclass(frozen=True)
class TaskConfig:
    physics: Physics
    lidar: Lidar
    gait: Gait
    mapping: Mapping
    head_angle: HeadAngle
    fitness: Fitness
    episode: Episode
    collision: Collision
    inputs: Inputs = Inputs()
    robot: Robot = Robot()

    @property
    def num_inputs(self) -> int:
        """The network's input count for this task's input set."""
        return self.inputs.sectors + 3 if self.inputs.set == "nav" else contract.LIDAR_USED_RAYS

    def replace(self, **sections: dict[str, Any]) -> "TaskConfig":
        """A copy with some keys of some sections changed: ``cfg.replace(physics={"physics_hz": 240})``."""
        return _build(self.to_dict(), sections, "override")

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The stored form (best.pkl, run.json, the export's TASK_JSON and its sha256). A robot
        equal to ``Robot()`` is left out: every controller stored before ``[robot]`` existed
        keeps its bytes, and a robot of one's own is recorded wherever the task is."""
        d = dataclasses.asdict(self)
        if self.robot == Robot():
            del d["robot"]
        return d


_CLASSES = {"physics": Physics, "lidar": Lidar, "gait": Gait, "mapping": Mapping, "head_angle": HeadAngle,
            "fitness": Fitness, "episode": Episode, "collision": Collision, "inputs": Inputs, "robot": Robot}


def _build(base: dict[str, Any], overrides: dict[str, Any], source: str) -> TaskConfig:
    merged = {name: dict(base.get(name, {})) for name in _CLASSES}
    for section, values in overrides.items():
        if section not in _CLASSES:
            raise ConfigError(f"{source}: unknown section [{section}] (known: {', '.join(_CLASSES)})")
        if not isinstance(values, dict):
            raise ConfigError(f"{source}: [{section}] must be a table")
        known = {f.name for f in dataclasses.fields(_CLASSES[section])}
        for key, value in values.items():
            if key not in known:
                raise ConfigError(f"{source}: unknown key '{key}' in [{section}]")
            merged[section][key] = value
    sections = {}
    for name, cls in _CLASSES.items():
        fields = dataclasses.fields(cls)
        missing = [f.name for f in fields if f.name not in merged[name] and f.default is dataclasses.MISSING]
        if missing:
            raise ConfigError(f"{source}: [{name}] is missing {', '.join(missing)}")
        kwargs = {}
        for f in fields:
            if f.name not in merged[name]:
                continue  # a field with a default, absent from an older stored task
            v = merged[name][f.name]
            want = {"int": int, "float": float, "str": str}[f.type if isinstance(f.type, str) else f.type.__name__]
            if want is float and isinstance(v, int) and not isinstance(v, bool):
                v = float(v)
            if not isinstance(v, want) or isinstance(v, bool):
                raise ConfigError(f"{source}: [{name}] {f.name} must be {want.__name__}, not {v!r}")
            kwargs[f.name] = v
        sections[name] = cls(**kwargs)
    cfg = TaskConfig(**sections)
    _validate(cfg, source)
    return cfg


def _validate(cfg: TaskConfig, source: str) -> None:
    checks = [
        (cfg.physics.physics_hz > 0 and abs(cfg.physics.substeps - cfg.physics.physics_hz * cfg.physics.control_period_s) < 1e-6,
         "physics_hz x control_period_s must be a whole number of substeps"),
        (cfg.lidar.backend in ("analytic", "pybullet"), f"lidar backend must be 'analytic' or 'pybullet', not {cfg.lidar.backend!r}"),
        (0 < cfg.lidar.max_range_m <= 65.534, "lidar max_range_m must be in (0, 65.534]"),
        (0 < cfg.gait.alpha_rad <= contract.JOINT_LIMIT_RAD,
         f"gait alpha_rad must be in (0, {contract.JOINT_LIMIT_RAD:.4f}] (the joints' limit)"),
        (cfg.gait.offset_joints in ("head", "all", "travel"),
         f"gait offset_joints must be 'head', 'all' or 'travel', not {cfg.gait.offset_joints!r}"),
        (cfg.mapping.tau > 0, "mapping tau must be positive"),
        (cfg.mapping.a >= 0 and cfg.mapping.b >= 0, "mapping a and b must be 0 or more (omega = a + b sigmoid runs the wave forward)"),
        ((cfg.mapping.a + cfg.mapping.b) * cfg.physics.control_period_s < 2 * math.pi,
         "mapping a + b must keep omega x control_period_s below 2 pi (the gait phase wraps once a step)"),
        (0 < cfg.head_angle.max_deg <= 180, "head_angle max_deg must be in (0, 180]"),
        (cfg.mapping.phi0_slew >= 0, "mapping phi0_slew must be 0 (off) or positive"),
        (cfg.inputs.set in INPUT_SETS, f"inputs set must be one of {', '.join(INPUT_SETS)}, not {cfg.inputs.set!r}"),
        (cfg.inputs.sectors > 0 and contract.LIDAR_USED_RAYS % cfg.inputs.sectors == 0,
         f"inputs sectors must divide the {contract.LIDAR_USED_RAYS} used rays, not {cfg.inputs.sectors}"),
        (0 < cfg.inputs.goal_range_m <= 65.534, "inputs goal_range_m must be in (0, 65.534]"),
        (0 < cfg.inputs.sector_range_m <= cfg.lidar.max_range_m,
         f"inputs sector_range_m must be in (0, {cfg.lidar.max_range_m:g}] (the LiDAR's max_range_m)"),
        (cfg.episode.max_steps > 0, "episode max_steps must be positive"),
        (cfg.robot.wheel_model in WHEEL_MODELS,
         f"robot wheel_model must be one of {', '.join(WHEEL_MODELS)}, not {cfg.robot.wheel_model!r}"),
        (min(cfg.robot.link_length_m, cfg.robot.link_width_m, cfg.robot.link_height_m, cfg.robot.link_mass_kg,
             cfg.robot.wheel_radius_m, cfg.robot.wheel_width_m) > 0,
         "robot link and wheel sizes and link_mass_kg must be positive"),
        (cfg.robot.wheel_mass_kg >= 0, "robot wheel_mass_kg must be 0 or more"),
        (cfg.robot.wheel_radius_m > cfg.robot.link_height_m / 2,
         "robot wheel_radius_m must be more than half link_height_m (the wheels carry the body clear of the ground)"),
        (min(cfg.robot.joint_torque_limit_nm, cfg.robot.joint_speed_limit_rad_s, cfg.robot.servo_time_constant_s) > 0,
         "robot joint_torque_limit_nm, joint_speed_limit_rad_s and servo_time_constant_s must be positive"),
        (cfg.robot.lateral_friction >= 0 and 0 <= cfg.robot.rolling_friction_ratio <= 1,
         "robot lateral_friction must be 0 or more and rolling_friction_ratio in [0, 1]"),
        (cfg.fitness.x_min_m < cfg.fitness.x_max_m, "fitness x_min_m must be below x_max_m"),
    ]
    for ok, message in checks:
        if not ok:
            raise ConfigError(f"{source}: {message}")


def preset_names() -> list[str]:
    """The shipped presets, by name (``snakeneat/presets/*.toml``)."""
    return sorted(p.stem for p in PRESETS_DIR.glob("*.toml"))


def load_preset(name: str = "paper", _chain: tuple[str, ...] = ()) -> TaskConfig:
    """``paper`` is complete; every other preset is read on top of the one it ``extends``
    (``paper`` unless it says)."""
    path = PRESETS_DIR / f"{name}.toml"
    if not path.is_file():
        raise ConfigError(f"unknown task preset '{name}' (known: {', '.join(preset_names())})")
    if name in _chain:
        raise ConfigError(f"task presets extend each other in a cycle: {' -> '.join(_chain + (name,))}")
    return load(path, base=None if name == "paper" else "paper", _chain=_chain + (name,))


def load(path: str | Path, base: TaskConfig | str | None = None, _chain: tuple[str, ...] = ()) -> TaskConfig:
    """Read a task TOML; keys it leaves out come from the preset its ``extends`` names, else
    from ``base`` (a TaskConfig or a preset name; default: no base, all keys required)."""
    path = Path(path)
    try:
        data = tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{path}: not valid TOML: {e}") from None
    extends = data.pop("extends", None)
    if extends is not None:
        if not isinstance(extends, str):
            raise ConfigError(f"{path}: extends must be a preset name, not {extends!r}")
        base = extends
    if isinstance(base, str):
        base = load_preset(base, _chain)
    return _build(base.to_dict() if base else {}, data, str(path))


def load_task(spec: str) -> TaskConfig:
    """A preset name, or a TOML file read on top of the ``paper`` preset (or the one it extends)."""
    if (PRESETS_DIR / f"{spec}.toml").is_file():
        return load_preset(spec)
    if Path(spec).suffix == ".toml" or Path(spec).exists():
        return load(spec, base="paper")
    raise ConfigError(f"unknown task '{spec}' (presets: {', '.join(preset_names())}; or a .toml file)")


def from_dict(data: dict[str, Any], source: str) -> TaskConfig:
    """A complete task config from its ``to_dict()`` form (as stored in best.pkl)."""
    return _build({}, data, source)


def resolve_task(spec: str | None, stored: dict[str, Any] | None, source: str) -> TaskConfig:
    """The task a controller runs with: ``spec`` if given, else the one stored with the
    genome (best.pkl / best.json), else the ``paper`` preset."""
    if spec:
        return load_task(spec)
    if stored:
        return from_dict(stored, f"{source} (task)")
    return load_preset("paper")
