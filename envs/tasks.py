"""The suite's tasks, one :class:`TaskSpec` each, in one table: :data:`TASKS`.

A task's spec is everything the project decides about it: its id, its family (``point`` or
``arm``), its entry points and registered kwargs, its variants, its quality bars and those
of its training presets, and the report's figures that show it. Registration
(``envs.registration``), the agents that apply (``agents.agents_for``), the benchmark's jobs,
the report and the bars read the spec; none of them reads an id or a class name.

:func:`task_spec` gives the spec of any Gymnasium id: a task of the table, one added with
:func:`register_task`, or else a spec derived from the configuration of the environment the
id makes (its family by the configuration's class, its variants by the configuration's
switches, no bars). Importing this module imports neither MuJoCo nor an environment.
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import gymnasium as gym

from envs.variants import VARIANTS

NAMESPACE = "MinJerk"

#: The constructor keywords that switch a variant on (``envs.variants``: each variant's
#: ``switch``), which are also the configuration's fields that hold the variant objects.
VARIANT_SWITCHES = tuple(variant.switch for variant in VARIANTS)

#: The suite's families: family -> the configuration class of its environments.
FAMILY_CONFIGS = {
    "point": "envs.point_config:PointReachConfig",
    "arm": "envs.arm_config:ArmReachConfig",
}
_POINT = "envs.point_reach:PointReachEnv"
_POINT_VECTOR = "envs.point_reach_vector:PointReachVectorEnv"
_ARM = "envs.arm_reach:ArmReachEnv"


@dataclass(frozen=True)
class Bar:
    """A quality bar of a trained policy: ``metric`` of the bars' summary (medians over the
    held-out episodes; ``agents.training.summarise``) at most ``limit``, or at least it where
    ``at_least``. ``name`` is its key in ``evaluation.json`` (default: ``metric``)."""

    metric: str
    limit: float
    at_least: bool = False
    name: str = ""

    def __post_init__(self) -> None:
        if not self.name:
            object.__setattr__(self, "name", self.metric)


@dataclass(frozen=True)
class Preset:
    """A training preset named after its task with a ``suffix`` (``PointReach1D-v0-order2``):
    its bars, and whether it is a ``stage`` (a step of a recipe that a later stage starts
    from, not a policy the report shows)."""

    suffix: str
    bars: tuple[Bar, ...] = ()
    stage: bool = False


@dataclass(frozen=True)
class TaskSpec:
    """One task.

    ``id``: the Gymnasium id. ``family``: ``"point"``, ``"arm"`` or None (a task outside the
    suite's families). ``entry_point`` and ``vector_entry_point``: Gymnasium's (``"module:Class"``
    or a callable). ``kwargs``: the ``gym.make`` kwargs it is registered with. ``variants``:
    the names of its variants (by default the :data:`VARIANT_SWITCHES` its kwargs switch on).
    ``bars``: the bars of its trained policy (none: it claims no pass). ``presets``: the
    training presets named after it. ``figures``: the report's figures drawn from this task
    beyond those of every task and of every variant (``arm_centre_out``: the hand paths of its
    first episodes; ``speed_profiles_by_order``: its policies of other cost orders).
    """

    id: str
    family: str | None
    entry_point: str | Callable[..., gym.Env]
    kwargs: Mapping[str, Any] = field(default_factory=dict)
    vector_entry_point: str | Callable[..., Any] | None = None
    variants: tuple[str, ...] | None = None
    bars: tuple[Bar, ...] = ()
    presets: tuple[Preset, ...] = ()
    figures: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "kwargs", dict(self.kwargs))
        if self.variants is None:
            object.__setattr__(self, "variants", variants_of(self.kwargs))

    @property
    def name(self) -> str:
        """The id without its namespace: the name of its ``models/`` and result files."""
        return self.id.split("/")[-1]

    def with_kwargs(self, **kwargs: Any) -> TaskSpec:
        """The spec of ``gym.make(id, **kwargs)``: kwargs merged, variants of the merge."""
        if not kwargs:
            return self
        return replace(self, kwargs={**self.kwargs, **kwargs}, variants=None)

    def bars_by_name(self) -> dict[str, tuple[Bar, ...]]:
        """Preset or folder name -> its bars: the task's own name and each preset's."""
        out = {self.name: self.bars}
        out.update({self.name + preset.suffix: preset.bars for preset in self.presets})
        return out

    def policy_names(self) -> tuple[str, ...]:
        """The names of the policies the report shows: the task's and its presets' that are
        not stages."""
        return (self.name, *(self.name + p.suffix for p in self.presets if not p.stage))


def variants_of(source: Mapping[str, Any] | Any) -> tuple[str, ...]:
    """The variants that kwargs (a mapping: a truthy switch) or a task's configuration (its
    variant objects, None where off) switch on, in :data:`VARIANT_SWITCHES` order."""
    if isinstance(source, Mapping):
        return tuple(name for name in VARIANT_SWITCHES if source.get(name))
    return tuple(name for name in VARIANT_SWITCHES if getattr(source, name, None))


def family_of(config: Any) -> str | None:
    """The family whose configuration class ``config`` is an instance of; None for others.

    A family's module is not imported for the check: a configuration of a module not loaded
    yet cannot be one of its instances.
    """
    for family, target in FAMILY_CONFIGS.items():
        module, _, name = target.partition(":")
        loaded = sys.modules.get(module)
        if loaded is not None and isinstance(config, getattr(loaded, name)):
            return family
    return None


# ---- the suite ---------------------------------------------------------------------------

_POINT_NOMINAL_BARS = (
    Bar("endpoint_error_rel", 0.01),
    Bar("terminal_speed_rel", 0.05),
    Bar("success", 0.95, at_least=True),
    Bar("jerk_ratio", 1.10),
)
_POINT_VARIANT_BARS = (Bar("success", 0.90, at_least=True),)
_ORDER_BARS = (Bar("endpoint_error_rel", 0.01),)
_ARM_BARS = (
    Bar("endpoint_error", 0.005, name="endpoint_error_m"),
    Bar("success", 0.90, at_least=True),
    Bar("jerk_ratio", 1.5),
)
#: The tasks of the competing costs (``envs.costs``): the cost's own ratio and success.
_TORQUE_CHANGE_BARS = (
    Bar("endpoint_error", 0.005, name="endpoint_error_m"),
    Bar("success", 0.90, at_least=True),
    Bar("torque_change_ratio", 1.5),
)
_VARIANCE_BARS = (Bar("success", 0.90, at_least=True), Bar("variance_ratio", 1.5))


def _point(name: str, kwargs: dict, bars: tuple[Bar, ...], **options: Any) -> TaskSpec:
    """A point-mass task: its single and its native vector environment."""
    return TaskSpec(
        f"{NAMESPACE}/{name}", "point", _POINT, kwargs, _POINT_VECTOR, bars=bars, **options
    )


def _arm(name: str, kwargs: dict, bars: tuple[Bar, ...] = _ARM_BARS, **options: Any) -> TaskSpec:
    """An arm task (no vector environment of its own), with the arm's bars by default."""
    return TaskSpec(f"{NAMESPACE}/{name}", "arm", _ARM, kwargs, bars=bars, **options)


#: The suite. The point-mass variants need a wider action range: the feedback correction
#: after a jump or a push is several times the nominal peak jerk; so does the least-variance
#: reach, whose last input is 2.6 times the minimum-jerk peak (docs/hypotheses.md). MuJoCo
#: is imported only when an arm task is made.
TASKS: tuple[TaskSpec, ...] = (
    _point(
        "PointReach1D-v0",
        {"dim": 1},
        _POINT_NOMINAL_BARS,
        presets=(
            Preset("-stage1", stage=True),
            Preset("-pushes", _POINT_VARIANT_BARS, stage=True),
            Preset("-order2", _ORDER_BARS),
            Preset("-order4-stage1", _ORDER_BARS, stage=True),
            Preset("-order4", _ORDER_BARS),
        ),
        figures=("speed_profiles_by_order",),
    ),
    _point("PointReach2D-v0", {"dim": 2}, _POINT_NOMINAL_BARS),
    _point("PointReach3D-v0", {"dim": 3}, _POINT_NOMINAL_BARS),
    _point(
        "PointReach2D-TargetJump-v0",
        {"dim": 2, "target_jump": True, "action_scale": 8.0},
        _POINT_VARIANT_BARS,
        presets=(Preset("-stage1", stage=True),),
    ),
    _point(
        "PointReach2D-Perturbed-v0",
        {"dim": 2, "perturbation": True, "action_scale": 4.0},
        _POINT_VARIANT_BARS,
    ),
    _point(
        "PointReach1D-Variance-v0",
        {"dim": 1, "cost": "variance", "command_noise": 0.02, "action_scale": 4.0},
        _VARIANCE_BARS,
        presets=(Preset("-stage1", stage=True),),
    ),
    _arm(
        "ArmReach-v0",
        {},
        presets=(Preset("-stage1", _ARM_BARS, stage=True),),
        figures=("arm_centre_out",),
    ),
    _arm(
        "ArmReach-TargetJump-v0",
        {"target_jump": True},
        presets=(Preset("-stage1", _ARM_BARS, stage=True),),
    ),
    _arm("ArmReach-Perturbed-v0", {"perturbation": True}),
    _arm("ArmReach-TorqueChange-v0", {"cost": "torque_change"}, _TORQUE_CHANGE_BARS),
)

_SUITE = {spec.id: spec for spec in TASKS}
_REGISTERED: dict[str, TaskSpec] = {}


def register_spec(spec: TaskSpec) -> None:
    """Register ``spec``'s id with Gymnasium, unless Gymnasium knows the id already.

    No ``max_episode_steps`` is registered: every episode ends by itself at its horizon
    (``envs.registration``).
    """
    if spec.id not in gym.registry:
        gym.register(
            id=spec.id,
            entry_point=spec.entry_point,
            vector_entry_point=spec.vector_entry_point,
            kwargs=dict(spec.kwargs),
            max_episode_steps=None,
        )


def register_task(spec: TaskSpec) -> None:
    """Add a task of your own: its spec decides its family, variants and bars as the suite's
    do, and its id is registered with Gymnasium unless it is registered already (by
    ``gym.register`` before this call). ValueError if the id is a task already."""
    if spec.id in _SUITE or spec.id in _REGISTERED:
        raise ValueError(f"task {spec.id!r} is already registered")
    register_spec(spec)
    _REGISTERED[spec.id] = spec


def unregister_task(env_id: str) -> None:
    """Remove a task added by :func:`register_task` and its Gymnasium registration (KeyError
    if there is none); the suite's tasks stay."""
    if env_id in _SUITE:
        raise ValueError(f"task {env_id!r} is one of the suite's own tasks")
    del _REGISTERED[env_id]
    gym.registry.pop(env_id, None)


def known_tasks() -> tuple[TaskSpec, ...]:
    """The suite's tasks and those added by :func:`register_task`, in that order."""
    return TASKS + tuple(_REGISTERED.values())


def registered_spec(env_id: str | None) -> TaskSpec | None:
    """The spec of a task of the table or of :func:`register_task`; None for any other id."""
    return _SUITE.get(env_id) or _REGISTERED.get(env_id)  # type: ignore[arg-type]


def task_spec(env_id: str, **kwargs: Any) -> TaskSpec:
    """The spec of ``gym.make(env_id, **kwargs)``.

    A task of the table or of :func:`register_task` gives its spec (with ``kwargs`` merged);
    any other id gives a spec derived from the environment it makes (the environment is made
    and closed): :func:`spec_from_config` of its ``unwrapped.config``.
    """
    spec = registered_spec(env_id)
    if spec is not None:
        return spec.with_kwargs(**kwargs)
    made = gym.make(env_id, **kwargs)
    try:
        config = getattr(made.unwrapped, "config", None)
    finally:
        made.close()
    registered = gym.spec(env_id)
    return spec_from_config(env_id, config, registered.entry_point, {**registered.kwargs, **kwargs})


def spec_from_config(
    env_id: str | None,
    config: Any,
    entry_point: str | Callable[..., gym.Env] | None = None,
    kwargs: Mapping[str, Any] | None = None,
) -> TaskSpec:
    """The spec of a task outside the table, from its configuration: the family whose
    configuration class ``config`` is an instance of (:func:`family_of`), the variants it
    switches on, no bars, no presets, no figures of its own."""
    return TaskSpec(
        env_id or "",
        family_of(config),
        entry_point or "",
        kwargs or {},
        variants=variants_of(config),
    )
