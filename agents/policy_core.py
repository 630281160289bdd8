"""What the suite's PPO policies share: a headless SB3 policy around an extractor that outputs
the mean action and the value itself, the checks of its keyword arguments, and the clock's
Fourier features (``agents.policies`` for the point mass, ``agents.arm_policy`` for the arm).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn
from torch.distributions import Normal


def mlp(sizes: list[int], activation: type[nn.Module]) -> nn.Sequential:
    layers: list[nn.Module] = []
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        layers.append(nn.Linear(a, b))
        if i < len(sizes) - 2:
            layers.append(activation())
    return nn.Sequential(*layers)


def check_log_std_min(value: float) -> float:
    value = float(value)
    if not -20.0 <= value < 2.0:
        raise ValueError(f"log_std_min must be in [-20, 2), got {value}")
    return value


def clock_frequencies(count: int) -> th.Tensor:
    """pi f for f = 1..count: the frequencies of the clock's Fourier features."""
    return np.pi * th.arange(1, count + 1, dtype=th.float32)


def fourier_features(tau: th.Tensor, frequencies: th.Tensor) -> th.Tensor:
    """(batch, 1) time to go -> (batch, 2F): sin, then cos, of each frequency times tau."""
    phase = tau * frequencies
    return th.cat([th.sin(phase), th.cos(phase)], dim=1)


def check_time_features(value: int) -> int:
    try:  # whole numbers only (3 or 3.0); NaN, 2.5, "3" and True are refused
        whole = not isinstance(value, (bool, str)) and float(value).is_integer()
    except (TypeError, ValueError):
        whole = False
    if not whole or not 0 <= value <= 64:
        raise ValueError(f"time_features must be an integer in [0, 64], got {value!r}")
    return int(value)


def check_time_scaling(value: float | None, actor: str) -> float | None:
    if value is None:
        return None
    if actor != "gain":
        raise ValueError(f"time_scaling needs actor='gain', got actor={actor!r}")
    try:  # numbers only: True and "0.1" are refused
        number = float("nan") if isinstance(value, (bool, str)) else float(value)
    except (TypeError, ValueError):
        number = float("nan")
    if not 0.0 <= number <= 10.0:  # NaN fails too
        raise ValueError(f"time_scaling must be None or a number in [0, 10], got {value!r}")
    return number


def as_slice(indices: list[int]) -> slice:
    """Consecutive indices -> the slice that reads them (ValueError if they have a gap)."""
    if indices != list(range(indices[0], indices[0] + len(indices))):
        raise ValueError(f"indices {indices} are not consecutive")
    return slice(indices[0], indices[0] + len(indices))


class HeadlessPolicy(ActorCriticPolicy):
    """SB3's ``ActorCriticPolicy`` around an extractor that outputs the mean action (then, with
    ``state_dependent_std``, the log std offsets) and the value itself: no extra linear heads.

    The extractor lists its last layers and their initial gains in ``heads()`` and the rows of
    its actor's last layer that make gains in ``gain_rows``; with ``time_scaling`` those rows
    start at zero (the ``zero`` agent).
    """

    #: the kind of actor (``time_scaling`` needs "gain"); AxisSharedPolicy sets its own
    actor_kind = "gain"

    def __init__(
        self,
        *args: Any,
        state_dependent_std: bool = False,
        log_std_min: float = -20.0,
        time_features: int = 0,
        time_scaling: float | None = None,
        **kwargs: Any,
    ):
        kwargs.setdefault("activation_fn", nn.Tanh)
        self.time_features = check_time_features(time_features)
        self.time_scaling = check_time_scaling(time_scaling, self.actor_kind)
        self.state_dependent_std = bool(state_dependent_std)
        self.log_std_min = check_log_std_min(log_std_min)
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            state_dependent_std=self.state_dependent_std,
            log_std_min=self.log_std_min,
            time_features=self.time_features,
            time_scaling=self.time_scaling,
        )
        return data

    def _get_action_dist_from_latent(self, latent_pi: th.Tensor):
        dim = int(self.action_space.shape[0])
        log_std = self.log_std
        if self.state_dependent_std:
            log_std = log_std + latent_pi[:, dim:]
        log_std = th.clamp(log_std, self.log_std_min, 2.0)
        # SB3's DiagGaussianDistribution.proba_distribution, the same numbers, without the
        # argument checks of torch's Normal (a tenth of a rollout step's policy time). A NaN
        # mean is then no longer refused here; the envs refuse the NaN action it samples.
        mean = latent_pi[:, :dim]
        dist = self.action_dist
        dist.distribution = Normal(mean, log_std.exp().expand_as(mean), validate_args=False)
        return dist

    def _hidden_sizes(self, head: str = "pi") -> list[int]:
        """The hidden sizes of the actor (``head="pi"``) or the critic (``"vf"``): ``net_arch``
        as a list is both; as SB3's ``dict(pi=[...], vf=[...])`` each names its own
        (a missing one is the other's, and [64, 64] when neither is given)."""
        arch = self.net_arch
        if isinstance(arch, dict):
            other = "vf" if head == "pi" else "pi"
            arch = arch.get(head, arch.get(other, [64, 64]))
        return list(arch) if arch else [64, 64]

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        self.action_net = nn.Identity()
        self.value_net = nn.Identity()
        if self.ortho_init:  # SB3's gains for the last layers: 0.01 (policy), 1 (value)
            for head, gain in self.mlp_extractor.heads():
                nn.init.orthogonal_(head[-1].weight, gain=gain)
                nn.init.zeros_(head[-1].bias)
            if self.time_scaling is not None:
                # the time-to-go factor can be large at the last step (~600 for jerk with
                # c = 0.1): start from zero gains (the `zero` agent), not from random ones
                # that it would blow up into saturated commands
                with th.no_grad():
                    self.mlp_extractor.actor[-1].weight[self.mlp_extractor.gain_rows] = 0.0
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )
