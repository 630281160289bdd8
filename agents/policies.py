"""Policy networks for PPO on the point-mass tasks.

``AxisSharedPolicy`` is SB3's ``ActorCriticPolicy`` with an actor that applies ONE small MLP
to every coordinate axis: the mean action on axis i is ``f(e_i, e_i', ..., e_i^(n-1), tau, h)``
with the same weights for every i. The point-mass dynamics and reward are the same on every
axis (the jerk cost and the terminal error are sums over axes, the observation is the error
relative to the current target), so the optimal controller is one scalar law applied per
axis; weight sharing is the structural prior that states this symmetry (as a convolution
states translation symmetry), not a change of the task. With the default ``actor="mlp"``, in
1-D it is a plain MLP.

With ``actor="gain"`` the actor is linear in the state with time-varying gains: the mean action on
axis i is ``sum_k g_k(tau, h) e_i^(k)``, the gains ``g`` an MLP of the time features alone. The
point mass is linear and its reward quadratic, so the optimal law is of this form (finite-horizon
LQ: ``agents.point_baselines.lq_solution``); this is the time-varying analogue of the linear
policies of Mania et al. (2018). It is a stronger prior than the axis sharing: the policy can
only ever be a linear feedback law, so it says nothing about how a generic network moves.

With ``time_scaling=c`` (gain actor only) the gain on derivative k is divided by
``(tau + c)^(n-k)``, tau the time to go: ``mean = sum_k g_k(tau, h) e^(k) / (tau + c)^(n-k)``.
Time to go is the only time scale of a controller that re-plans, so the optimal gains grow as
it shrinks: Hoff & Arbib's minimum-jerk law is ``-(60 e / tau^3 + 36 e' / tau^2 + 9 e'' / tau)``,
and the LQ optimum of the reward times ``tau^(n-k)`` is about (56, 34, 9) early in the movement,
falling smoothly towards 0 at the end, where the finite terminal weight and the last steps take
over (``lq_solution``). Without the scaling the MLP must output gains that grow 10-100-fold
over the movement; with it, slowly varying numbers of order 1. The offset c bounds the factor
at the last step (tau = h) by ``(h + c)^-n``.

With ``time_features=F`` every network also sees ``sin(pi f tau)`` and ``cos(pi f tau)`` for
f = 1..F (a Fourier encoding of the clock, as the positional encodings of sequence models):
without it a tanh MLP of tau is nearly constant in tau, and the optimal gains are not.

With ``state_dependent_std=True`` the actor also outputs, per axis, an offset to SB3's
log standard deviation (``log_std + f_std(axis i)``), so the exploration noise may differ along
the movement: small at the end, where noise in the last commands costs most in the terminal
term, larger early, where it explores the cost. SB3's state-independent ``log_std`` is the
default.

The critic is ``sum_i g(axis i) + v(observation)``: a shared per-axis MLP summed over axes
(the cost terms are sums over axes) plus an MLP of the whole observation for what is not
separable (the progress shaping term depends on the Euclidean distance).

Layout it relies on (``PointReachEnv``): observation = ``order`` blocks of ``dim`` values
(position, velocity, ... errors, block k holds derivative k of every axis), then the time to
go and the control step; action = ``dim`` values. ``order`` is inferred from the sizes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import torch as th
from stable_baselines3.common.policies import ActorCriticPolicy
from torch import nn

from agents.policy_core import (
    HeadlessPolicy,
    check_log_std_min,
    check_time_features,
    check_time_scaling,
    clock_frequencies,
    fourier_features,
    mlp,
)
from envs import checks

ACTORS = ("mlp", "gain")


def _check_actor(value: str) -> str:
    if value not in ACTORS:
        raise ValueError(f"actor must be one of {ACTORS}, got {value!r}")
    return value


def _check_memory_powers(value) -> tuple[float, ...]:
    """A sequence of finite powers >= 0, one per memory block."""
    try:
        powers = tuple(float(p) for p in value)
    except TypeError:
        raise ValueError(f"memory_powers must be a sequence of numbers, got {value!r}") from None
    if not all(np.isfinite(p) and p >= 0 for p in powers):
        raise ValueError(f"memory_powers must be finite numbers >= 0, got {value!r}")
    return powers


def _check_memory_globals(value) -> int:
    return checks.integer("memory_globals", value, 0)


def axis_layout(obs_size: int, dim: int) -> int:
    """The number of derivative blocks ``order`` of a point-mass observation; ValueError if none."""
    if dim < 1 or (obs_size - 2) % dim or (obs_size - 2) // dim < 1:
        raise ValueError(
            f"observation size {obs_size} does not fit the point-mass layout "
            f"order * dim + 2 with dim = {dim} (the action size)"
        )
    return (obs_size - 2) // dim


class AxisSharedExtractor(nn.Module):
    """Actor and critic heads; ``forward_actor`` returns the mean action (batch, dim).

    ``memory_powers`` (one number per per-axis memory block) and ``memory_globals`` read the
    event features of ``envs.memory.EventFeatures``: the blocks are gained as the state's
    are (the gain on block m divided by ``(tau + c)`` to its power), the globals join the
    clock that every head sees.
    """

    def __init__(
        self,
        obs_size: int,
        dim: int,
        net_arch: list[int],
        activation: type[nn.Module],
        state_dependent_std: bool = False,
        actor: str = "mlp",
        time_features: int = 0,
        time_scaling: float | None = None,
        memory_powers: tuple[float, ...] = (),
        memory_globals: int = 0,
        critic_arch: list[int] | None = None,
    ):
        super().__init__()
        self.dim = dim
        self.memory_globals = _check_memory_globals(memory_globals)
        memory_powers = _check_memory_powers(memory_powers)
        self.order = axis_layout(obs_size - self.memory_globals, dim) - len(memory_powers)
        if self.order < 1:
            raise ValueError(
                f"observation size {obs_size} leaves no state block for {len(memory_powers)} "
                f"memory blocks and {self.memory_globals} globals of dim {dim}"
            )
        self.gain_count = self.order + len(memory_powers)  # state blocks, then memory blocks
        self.outputs = 2 if state_dependent_std else 1
        self.actor_kind = _check_actor(actor)
        self.time_features = check_time_features(time_features)
        self.time_scaling = check_time_scaling(time_scaling, self.actor_kind)
        # observations have tau >= h > 0; the floor only guards c = 0 with a hand-made tau = 0
        self.tau_floor = 1e-3
        # the power n - k of the time-to-go factor of derivative k, then the memory blocks'
        powers = th.tensor(
            [float(self.order - k) for k in range(self.order)] + list(memory_powers),
            dtype=th.float32,
        )
        self.register_buffer("powers", powers, persistent=False)
        clock_size = 2 + self.memory_globals + 2 * self.time_features
        frequencies = clock_frequencies(self.time_features)
        # not persistent: derived from time_features, and saved policies stay loadable
        self.register_buffer("frequencies", frequencies, persistent=False)
        axis_size = self.gain_count + clock_size
        if actor == "gain":  # gains g_0..g_{n-1} (then the log std offset) from the clock
            self.actor = mlp(
                [clock_size, *net_arch, self.gain_count + self.outputs - 1], activation
            )
        else:
            self.actor = mlp([axis_size, *net_arch, self.outputs], activation)
        critic_arch = list(net_arch) if critic_arch is None else list(critic_arch)
        self.critic_axis = mlp([axis_size, *critic_arch, 1], activation)
        self.critic_full = mlp([obs_size + 2 * self.time_features, *critic_arch, 1], activation)
        self.latent_dim_pi = dim * self.outputs
        self.latent_dim_vf = 1
        self.gain_rows = slice(0, self.gain_count)  # the gains' rows of the actor's last layer

    def heads(self) -> list[tuple[nn.Sequential, float]]:
        """The networks whose last layers get SB3's initial gains (policy 0.01, value 1)."""
        return [(self.actor, 0.01), (self.critic_axis, 1.0), (self.critic_full, 1.0)]

    def widen_from(self, source: Any, theirs: dict, ours: dict, prefix: str) -> list[str]:
        """Fill this gain actor with memory (``memory_powers``, ``memory_globals``) in ``ours``
        (a policy's state dict, edited in place) from a memoryless one of the same order,
        ``theirs``: the same gains on the state, 0 on the memory blocks, the globals' inputs at
        0, so it starts as the source's law. The names filled; [] when the two are not of
        that kind."""
        if not all(getattr(e, "actor_kind", None) == "gain" for e in (self, source)):
            return []
        if self.order != source.order or source.gain_count != source.order:
            return []
        extra_gains, extra_inputs = self.gain_count - self.order, self.memory_globals
        linear = [i for i, layer in enumerate(self.actor) if hasattr(layer, "weight")]
        if not (extra_gains or extra_inputs) or len(linear) < 2:
            return []
        first = f"{prefix}actor.{linear[0]}.weight"
        last = f"{prefix}actor.{linear[-1]}"
        if ours[first].shape != (theirs[first].shape[0], theirs[first].shape[1] + extra_inputs):
            return []
        filled = [first]
        ours[first].zero_()
        ours[first][:, extra_inputs:] = theirs[first]  # the globals come first in the clock
        for name in (f"{last}.weight", f"{last}.bias"):
            if ours[name].shape[0] != theirs[name].shape[0] + extra_gains:
                return []
            ours[name].zero_()
            ours[name][: self.order] = theirs[name][: self.order]  # the state's gains
            ours[name][self.gain_count :] = theirs[name][self.order :]  # the noise offset
            filled.append(name)
        return filled

    def _load_from_state_dict(self, state_dict, prefix, *args, **kwargs):
        # policies saved while the buffer was persistent carry it: it is derived, drop it
        state_dict.pop(prefix + "frequencies", None)
        state_dict.pop(prefix + "powers", None)
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def clock(self, obs: th.Tensor) -> th.Tensor:
        """(batch, obs) -> (batch, G + 2 + 2F): the memory's globals, tau and h, then sin and
        cos of pi f tau, f = 1..F."""
        head = obs[:, -2 - self.memory_globals :]
        if not self.time_features:
            return head
        return th.cat([head, fourier_features(obs[:, -2:-1], self.frequencies)], dim=1)

    def blocks(self, obs: th.Tensor) -> th.Tensor:
        """(batch, obs) -> (batch, order + M, dim): derivative k of every axis in block k,
        then the M memory blocks."""
        size = self.gain_count * self.dim
        return obs[:, :size].reshape(obs.shape[0], self.gain_count, self.dim)

    def axes(self, obs: th.Tensor, clock: th.Tensor | None = None) -> th.Tensor:
        """(batch, obs) -> (batch, dim, order + clock): each axis's derivatives, then the clock."""
        clock = self.clock(obs) if clock is None else clock
        shared = clock[:, None, :].expand(obs.shape[0], self.dim, clock.shape[1])
        return th.cat([self.blocks(obs).transpose(1, 2), shared], dim=2)

    def gains(self, obs: th.Tensor, clock: th.Tensor | None = None) -> th.Tensor:
        """Gain actor: (batch, obs) -> (batch, order [+ 1]): the gains on e^(0..n-1), with the
        time-to-go factor of ``time_scaling`` applied, then (state_dependent_std) the log std
        offset."""
        clock = self.clock(obs) if clock is None else clock
        out = self.actor(clock)
        if self.time_scaling is None:
            return out
        tau = th.clamp(obs[:, -2:-1] + self.time_scaling, min=self.tau_floor)
        factor = tau ** (-self.powers)  # (batch, order + M)
        gains = self.gain_count
        return th.cat([out[:, :gains] * factor, out[:, gains:]], dim=1)

    def forward_actor(self, obs: th.Tensor, clock: th.Tensor | None = None) -> th.Tensor:
        """The mean action (batch, dim), then (state_dependent_std) the log std offsets."""
        clock = self.clock(obs) if clock is None else clock
        if self.actor_kind == "gain":
            out = self.gains(obs, clock)  # (batch, order + M [+ 1])
            gains = self.gain_count
            mean = (out[:, :gains, None] * self.blocks(obs)).sum(dim=1)  # (batch, dim)
            if self.outputs == 1:
                return mean
            return th.cat([mean, out[:, gains:].expand(obs.shape[0], self.dim)], dim=1)
        out = self.actor(self.axes(obs, clock))  # (batch, dim, outputs)
        return out.transpose(1, 2).reshape(obs.shape[0], self.dim * self.outputs)

    def forward_critic(self, obs: th.Tensor, clock: th.Tensor | None = None) -> th.Tensor:
        clock = self.clock(obs) if clock is None else clock
        per_axis = self.critic_axis(self.axes(obs, clock)).sum(dim=1)
        fourier = clock[:, 2 + self.memory_globals :]
        full = th.cat([obs, fourier], dim=1) if self.time_features else obs
        return per_axis + self.critic_full(full)

    def forward(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        clock = self.clock(obs)  # once for both heads
        return self.forward_actor(obs, clock), self.forward_critic(obs, clock)


class AxisSharedPolicy(HeadlessPolicy):
    """PPO policy with one MLP shared by the coordinate axes (see the module docstring).

    ``net_arch`` is a list of hidden sizes (default [64, 64]) used by the actor and both
    critic parts, or SB3's ``dict(pi=[...], vf=[...])`` with the actor's and the critic's;
    ``activation_fn`` defaults to tanh. Everything else is SB3's ``ActorCriticPolicy``
    (orthogonal initialisation, ``log_std_init``); with ``state_dependent_std=True`` the log std
    gets a learned per-axis offset; ``actor="gain"`` makes the actor a time-varying linear
    feedback law (see the module docstring). The log std is clamped to [``log_std_min``, 2]
    (default -20: no floor); a floor keeps PPO exploring.
    ``time_scaling=c`` divides the gain actor's gains by powers of the time to go plus c (see
    the module docstring; default None: no scaling).
    """

    def __init__(
        self,
        *args: Any,
        actor: str = "mlp",
        memory_powers: tuple[float, ...] = (),
        memory_globals: int = 0,
        **kwargs: Any,
    ):
        self.actor_kind = _check_actor(actor)
        self.memory_powers = _check_memory_powers(memory_powers)
        self.memory_globals = _check_memory_globals(memory_globals)
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["actor"] = self.actor_kind
        if self.memory_powers or self.memory_globals:
            data.update(memory_powers=self.memory_powers, memory_globals=self.memory_globals)
        return data

    def scale_actions(self, factor: float) -> None:
        """Multiply the mean action and the noise by ``factor`` (a warm start from a task whose
        action unit is ``factor`` times this one's: the same physical commands)."""
        if not factor > 0:
            raise ValueError(f"factor must be > 0, got {factor}")
        extractor = self.mlp_extractor
        last = extractor.actor[-1]
        # the rows of the last layer that make the mean (the gains, for the gain actor)
        rows = (
            extractor.gain_rows
            if extractor.actor_kind == "gain"
            else slice(0, None, extractor.outputs)
        )
        with th.no_grad():
            last.weight[rows] *= factor
            last.bias[rows] *= factor
            self.log_std += float(np.log(factor))

    def gain_schedule(self, steps: int) -> np.ndarray:
        """The gains of the gain actor at each control step of a ``steps``-step movement.

        Returns (steps, order): row k holds g_0..g_{n-1} at step k (time to go 1 - k/steps,
        control step 1/steps), so the mean action on each axis is ``sum_j g[k, j] e^(j)``
        in the observation's units (actions, not clipped). Compare them with
        ``agents.point_baselines.optimal_action_gains``: a policy is only pinned down along the
        states it visits, so gains far from the optimum's show what training never met.
        """
        extractor = self.mlp_extractor
        if extractor.actor_kind != "gain":
            raise ValueError(
                f"gain_schedule needs actor='gain', this policy has actor={extractor.actor_kind!r}"
            )
        steps = checks.integer("steps", steps, 1)
        k = np.arange(steps)
        size = extractor.gain_count * extractor.dim + extractor.memory_globals + 2
        obs = np.zeros((steps, size), dtype=np.float32)  # no event seen
        obs[:, -2], obs[:, -1] = 1.0 - k / steps, 1.0 / steps
        with th.no_grad():
            out = extractor.gains(th.as_tensor(obs, device=self.device))
        return out[:, : extractor.order].cpu().numpy().astype(np.float64)

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = AxisSharedExtractor(
            self.features_dim,
            int(self.action_space.shape[0]),
            self._hidden_sizes(),
            self.activation_fn,
            self.state_dependent_std,
            self.actor_kind,
            self.time_features,
            self.time_scaling,
            self.memory_powers,
            self.memory_globals,
            critic_arch=self._hidden_sizes("vf"),
        )


class StateStdMlpPolicy(ActorCriticPolicy):
    """SB3's ``MlpPolicy`` with a state-dependent exploration noise, for tasks without axes.

    The action head outputs the mean action and an offset to ``log_std`` (clamped to
    [``log_std_min``, 2] in all; default -20), both linear in the actor's last hidden layer;
    the offsets start at 0, so the initial policy is SB3's. Used for the arm, whose terminal
    term punishes noise in the last commands as the point mass's does.
    """

    def __init__(self, *args: Any, log_std_min: float = -20.0, **kwargs: Any):
        self.log_std_min = check_log_std_min(log_std_min)
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data["log_std_min"] = self.log_std_min
        return data

    def _build(self, lr_schedule) -> None:
        super()._build(lr_schedule)
        dim = int(self.action_space.shape[0])
        self.action_net = nn.Linear(self.mlp_extractor.latent_dim_pi, 2 * dim)
        if self.ortho_init:
            nn.init.orthogonal_(self.action_net.weight, gain=0.01)
            nn.init.zeros_(self.action_net.bias)
        self.optimizer = self.optimizer_class(
            self.parameters(), lr=lr_schedule(1), **self.optimizer_kwargs
        )

    def _get_action_dist_from_latent(self, latent_pi: th.Tensor):
        dim = int(self.action_space.shape[0])
        out = self.action_net(latent_pi)
        log_std = th.clamp(self.log_std + out[:, dim:], self.log_std_min, 2.0)
        return self.action_dist.proba_distribution(out[:, :dim], log_std)


#: Names that live in :mod:`agents.arm_policy`, resolved here too: the arm's shipped run
#: folders and configurations name ``agents.policies.ArmGainPolicy``.
_ARM_NAMES = ("ArmGainExtractor", "ArmGainPolicy", "ARM_MEMORY_SIZES", "ARM_MEMORY_POWERS")


def __getattr__(name: str) -> Any:
    if name in _ARM_NAMES:
        from agents import arm_policy

        return getattr(arm_policy, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
