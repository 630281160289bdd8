"""Task configurations built from an environment's flat constructor keywords.

A family's configuration is a frozen dataclass whose fields are the task's parameters, the
one list of them: :class:`KeywordConfig` maps the environment's keywords onto it (the reward
weights, each variant's switch and prefixed parameters, the rest by name), and
:meth:`KeywordConfig.parameters` gives the keywords and defaults back, which the tests hold
each environment's constructor, its docstring and the registered ``gym.make`` kwargs to.
"""

from __future__ import annotations

import dataclasses
from typing import Any, ClassVar

from envs.reaching import RewardWeights
from envs.variants import as_tuple, variant_from_kwargs, variant_parameters

__all__ = ["RENDER_ARGUMENTS", "KeywordConfig", "fixed"]

#: The environments' constructor arguments that are not the task's: how it is drawn.
RENDER_ARGUMENTS = ("render_mode", "width", "height")


def fixed(default: Any) -> Any:
    """A configuration field that the family fixes: not a constructor keyword."""
    return dataclasses.field(default=default, metadata={"fixed": True})


def _keyword_fields(cls) -> list:
    return [f for f in dataclasses.fields(cls) if not f.metadata.get("fixed")]


class KeywordConfig:
    """A task configuration that the environment builds from flat constructor keywords.

    The dataclass's fields are the list of the task's parameters. A field holding
    :class:`~envs.reaching.RewardWeights` takes the keywords ``cost_weight``,
    ``terminal_weight`` and ``progress_weight``; a variant field (named by the variant's
    ``switch``) takes the switch and the variant's prefixed parameters; every other field its
    own name. ``WEIGHTS`` and ``VARIANTS`` are the family's defaults of both. A field made
    with :func:`fixed` belongs to the family and is no constructor keyword.
    """

    WEIGHTS: ClassVar[RewardWeights] = RewardWeights()
    VARIANTS: ClassVar[tuple[Any, ...]] = ()

    @classmethod
    def parameters(cls) -> dict[str, Any]:
        """Constructor keyword -> default, in field order: what the env's constructor takes."""
        out: dict[str, Any] = {}
        variants = {variant.switch: variant for variant in cls.VARIANTS}
        for f in _keyword_fields(cls):
            if f.name == "weights":
                out.update(dataclasses.asdict(cls.WEIGHTS))
            elif f.name in variants:
                out[f.name] = False
                out.update(variant_parameters(variants[f.name]))
            else:
                out[f.name] = f.default
        return out

    @classmethod
    def from_env_kwargs(cls, kwargs: dict[str, Any]):
        """:meth:`from_kwargs` of an environment's constructor arguments (render ones left out)."""
        return cls.from_kwargs(
            **{key: value for key, value in kwargs.items() if key not in RENDER_ARGUMENTS}
        )

    @classmethod
    def from_kwargs(cls, **kwargs: Any):
        """The configuration of these constructor keywords (the rest at their defaults).

        An unknown keyword is a ``TypeError``, as for a function; a bad value a
        ``ValueError`` that names it.
        """
        unknown = set(kwargs) - set(cls.parameters())
        if unknown:
            raise TypeError(f"{cls.__name__} got unexpected keyword(s) {sorted(unknown)}")
        values: dict[str, Any] = {}
        variants = {variant.switch: variant for variant in cls.VARIANTS}
        for f in _keyword_fields(cls):
            if f.name == "weights":
                weights = dataclasses.asdict(cls.WEIGHTS)
                values[f.name] = RewardWeights(
                    **{name: kwargs.get(name, value) for name, value in weights.items()}
                )
            elif f.name in variants:
                switch = bool(kwargs.get(f.name, False))
                values[f.name] = variant_from_kwargs(variants[f.name], switch, kwargs)
            elif f.name in kwargs:
                values[f.name] = as_tuple(f.default, kwargs[f.name])
        return cls(**values)

    def check_variants(self) -> None:
        """Each variant field holds None or the family's variant type."""
        for variant in self.VARIANTS:
            value = getattr(self, variant.switch)
            if value is not None and not isinstance(value, type(variant)):
                raise ValueError(
                    f"{variant.switch} must be None or a {type(variant).__name__}, got {value!r}"
                )
