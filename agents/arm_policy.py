"""The arm's PPO policy: a feedback law with posture- and time-varying gains.

:class:`ArmGainPolicy` is the arm's analogue of ``agents.policies.AxisSharedPolicy`` with
``actor="gain"``: the same headless SB3 policy, time-to-go scaling, Fourier clock and
state-dependent noise (:mod:`agents.policy_core`), around an extractor that reads the
layout of ``envs.arm_reach`` and the event features of ``envs.arm_memory``.
"""

from __future__ import annotations

from typing import Any

import torch as th
from torch import nn

from agents.policy_core import (
    HeadlessPolicy,
    as_slice,
    check_time_features,
    check_time_scaling,
    clock_frequencies,
    fourier_features,
    mlp,
)


class ArmGainExtractor(nn.Module):
    """The arm's gain actor and critic; ``forward_actor`` returns the mean command (batch, 2).

    The mean command is ``G(context) x + b(context)``: ``x`` holds the two activations and the
    hand's position, velocity and acceleration relative to the target (the observation's
    units: A, A/D, A/D^2), the 2 x 8 gains ``G`` and the offsets ``b`` are an MLP of the context
    (joint angles and velocities, time to go, control step, amplitude and the clock's Fourier
    features). The hand-state gains are multiplied by the amplitude (A / 0.1 m: the torque a
    reach needs grows with its size while the observed errors are in units of A) and, with
    ``time_scaling=c``, divided by ``(tau + c)^(3-k)`` for derivative k, as the point mass's.
    The critic is an MLP of the observation and the clock's features.

    ``memory`` names the event features of ``envs.arm_memory.ArmEventFeatures`` that follow
    the arm's observation, in its order: ``hedge`` (2, gained as the hand's position) and
    ``push`` (2, gained as its acceleration) join the state ``x``, the flag ``jumped`` the
    context.
    """

    def __init__(
        self,
        obs_size: int,
        net_arch: list[int],
        activation: type[nn.Module],
        state_dependent_std: bool = False,
        time_features: int = 0,
        time_scaling: float | None = None,
        memory: tuple[str, ...] = (),
    ):
        from envs import arm_reach as ar

        super().__init__()
        self.memory = _check_arm_memory(memory)
        size = ar.OBS_SIZE + sum(ARM_MEMORY_SIZES[name] for name in self.memory)
        if obs_size != size:
            raise ValueError(
                f"observation size {obs_size} is not the arm's ({ar.OBS_SIZE}, envs.arm_reach) "
                f"with memory {self.memory} ({size})"
            )
        self.dim = 2
        self.outputs = 2 if state_dependent_std else 1
        self.time_features = check_time_features(time_features)
        self.time_scaling = check_time_scaling(time_scaling, "gain")
        self.tau_floor = 1e-3
        self.tau_index, self.amplitude_index = ar.OBS_TIME_TO_GO, ar.OBS_AMPLITUDE
        blocks = (ar.OBS_ACTIVATION, ar.OBS_HAND_POSITION, ar.OBS_HAND_VELOCITY)
        blocks += (ar.OBS_HAND_ACCELERATION,)
        state = [i for block in blocks for i in range(block.start, block.stop)]
        context = [*range(ar.OBS_JOINT_ANGLE.start, ar.OBS_JOINT_VELOCITY.stop)]
        context += [ar.OBS_TIME_TO_GO, ar.OBS_STEP_FRACTION, ar.OBS_AMPLITUDE]
        # The hot path reads both as slices (views: no gather, and no scatter in the backward
        # pass); the layout of envs.arm_reach makes each contiguous.
        self.state_slice = as_slice(state)
        self.context_slices = (as_slice(context[:4]), as_slice(context[4:]))
        # the power of the time to go of each state entry (activations: none) and whether the
        # amplitude multiplies it (the hand's errors, and the memory's blocks)
        powers = [0.0, 0.0, 3.0, 3.0, 2.0, 2.0, 1.0, 1.0]
        memory_blocks = [name for name in self.memory if name in ARM_MEMORY_POWERS]
        for name in memory_blocks:
            powers += [ARM_MEMORY_POWERS[name]] * 2
        self.memory_state = slice(ar.OBS_SIZE, ar.OBS_SIZE + 2 * len(memory_blocks))
        self.memory_globals = slice(self.memory_state.stop, obs_size)
        self.register_buffer("negative_powers", -th.tensor(powers), persistent=False)
        self.register_buffer("hand", th.tensor([p > 0 for p in powers]), persistent=False)
        frequencies = clock_frequencies(self.time_features)
        self.register_buffer("frequencies", frequencies, persistent=False)
        self.n_state = len(powers)
        gains = self.dim * self.n_state
        self.gain_rows = slice(0, gains)
        extra = self.dim * self.outputs  # the offsets b, then the log std offsets
        flags = self.memory_globals.stop - self.memory_globals.start
        self.actor = mlp(
            [len(context) + 2 * self.time_features + flags, *net_arch, gains + extra], activation
        )
        self.critic = mlp([obs_size + 2 * self.time_features, *net_arch, 1], activation)
        self.latent_dim_pi = self.dim * self.outputs
        self.latent_dim_vf = 1

    def heads(self) -> list[tuple[nn.Sequential, float]]:
        return [(self.actor, 0.01), (self.critic, 1.0)]

    def state(self, obs: th.Tensor) -> th.Tensor:
        """The entries ``x`` the gains act on (batch, n_state)."""
        if self.memory_state.start == self.memory_state.stop:
            return obs[:, self.state_slice]
        return th.cat([obs[:, self.state_slice], obs[:, self.memory_state]], dim=1)

    def widen_from(self, source: ArmGainExtractor, theirs: dict, ours: dict, prefix: str):
        """Fill this extractor's entries of ``ours`` (a policy's state dict, edited in place)
        from a memoryless one's ``theirs``: its law, with gains of 0 on the memory's blocks and
        weights of 0 on its flags, so the policy starts as the source's; its critic, blind to
        the memory. The names filled; [] when ``source`` is not a memoryless arm extractor of
        the same shape."""
        if getattr(source, "memory", None) != () or not self.memory or source.n_state != 8:
            return []
        names = {}
        for net in ("actor", "critic"):
            linear = [i for i, layer in enumerate(getattr(self, net)) if hasattr(layer, "weight")]
            names[net] = [f"{prefix}{net}.{i}" for i in (linear[0], linear[-1])]
        first_actor, last_actor = names["actor"]
        first_critic = names["critic"][0]
        obs_size = self.memory_state.start
        flags = self.memory_globals.stop - self.memory_globals.start
        wanted = {  # their shape for each of ours that is widened
            f"{first_actor}.weight": (0, -flags),
            f"{first_critic}.weight": (0, obs_size - self.memory_globals.stop),
            f"{last_actor}.weight": (self.dim * (source.n_state - self.n_state), 0),
            f"{last_actor}.bias": (self.dim * (source.n_state - self.n_state),),
        }
        for name, change in wanted.items():
            if name not in theirs or name not in ours:
                return []
            mine = tuple(ours[name].shape)
            if tuple(theirs[name].shape) != tuple(m + c for m, c in zip(mine, change, strict=True)):
                return []
        filled = []
        with th.no_grad():
            mine, their = ours[f"{first_actor}.weight"], theirs[f"{first_actor}.weight"]
            mine.zero_()
            mine[:, : their.shape[1]] = their  # the flags come last in the actor's input
            mine, their = ours[f"{first_critic}.weight"], theirs[f"{first_critic}.weight"]
            mine.zero_()
            mine[:, :obs_size] = their[:, :obs_size]  # the memory, between obs and clock
            mine[:, self.memory_globals.stop :] = their[:, obs_size:]
            for suffix in ("weight", "bias"):
                mine, their = ours[f"{last_actor}.{suffix}"], theirs[f"{last_actor}.{suffix}"]
                mine.zero_()
                n, m = source.n_state, self.n_state
                for d in range(self.dim):  # the gains, row d * n_state + entry
                    mine[d * m : d * m + n] = their[d * n : (d + 1) * n]
                mine[self.dim * m :] = their[self.dim * n :]  # the offsets and noise
            filled += [f"{first_actor}.weight", f"{first_critic}.weight"]
            filled += [f"{last_actor}.weight", f"{last_actor}.bias"]
        return filled  # the tensors of equal shape are copied by the caller

    def features(self, obs: th.Tensor) -> th.Tensor:
        """(batch, obs) -> (batch, 2F): sin and cos of pi f tau, f = 1..F."""
        return fourier_features(obs[:, self.tau_index, None], self.frequencies)

    def gains(
        self, obs: th.Tensor, features: th.Tensor | None = None
    ) -> tuple[th.Tensor, th.Tensor]:
        """(batch, obs) -> the gains on the state entries (batch, 2, n_state) and the rest of the
        actor's outputs (batch, 2 [+ 2]): the offsets b, then (state_dependent_std) the log std
        offsets."""
        features = self.features(obs) if features is None else features
        joints, rest = self.context_slices
        inputs = [obs[:, joints], obs[:, rest], features]
        if self.memory_globals.start < self.memory_globals.stop:
            inputs.append(obs[:, self.memory_globals])
        out = self.actor(th.cat(inputs, dim=1))
        amplitude = obs[:, self.amplitude_index, None]
        scale = th.where(self.hand, amplitude, 1.0)
        if self.time_scaling is not None:
            tau = th.clamp(obs[:, self.tau_index, None] + self.time_scaling, min=self.tau_floor)
            scale = scale * tau**self.negative_powers
        gains = out[:, self.gain_rows].reshape(-1, self.dim, self.n_state) * scale[:, None, :]
        return gains, out[:, self.gain_rows.stop :]

    def forward_actor(self, obs: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        gains, rest = self.gains(obs, features)
        mean = (gains * self.state(obs)[:, None, :]).sum(dim=2) + rest[:, : self.dim]
        return th.cat([mean, rest[:, self.dim :]], dim=1)

    def forward_critic(self, obs: th.Tensor, features: th.Tensor | None = None) -> th.Tensor:
        features = self.features(obs) if features is None else features
        return self.critic(th.cat([obs, features], dim=1))

    def forward(self, obs: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        features = self.features(obs)
        return self.forward_actor(obs, features), self.forward_critic(obs, features)


#: Entries each event feature of ``envs.arm_memory`` adds to the arm's observation.
ARM_MEMORY_SIZES = {"hedge": 2, "push": 2, "jumped": 1}
#: The power of the time to go that divides the gain of each per-axis feature.
ARM_MEMORY_POWERS = {"hedge": 3.0, "push": 1.0}


def _check_arm_memory(value) -> tuple[str, ...]:
    names = (value,) if isinstance(value, str) else tuple(value or ())
    order = tuple(ARM_MEMORY_SIZES)
    if any(name not in ARM_MEMORY_SIZES for name in names) or list(names) != sorted(
        set(names), key=order.index
    ):
        raise ValueError(
            f"memory must name event features of envs.arm_memory among {order}, each once and "
            f"in that order (the layout of ArmEventFeatures), got {value!r}"
        )
    return names


class ArmGainPolicy(HeadlessPolicy):
    """PPO policy for the arm whose actor is a feedback law with posture- and time-varying gains
    (:class:`ArmGainExtractor`): the arm's analogue of ``AxisSharedPolicy(actor="gain")``.

    The arm is not linear, but the ``feedback`` agent's command is, to first order, linear in
    the hand's errors and the activations with gains that depend on the posture (Jacobian, mass
    matrix) and the time to go (Hoff & Arbib's law), plus velocity terms (Coriolis, damping) in
    the offsets; this actor has that form. Keyword arguments as ``AxisSharedPolicy``'s, without
    ``actor``, and ``memory``: the event features the observation carries after the arm's own
    (``envs.arm_memory.ArmEventFeatures``: ``("hedge", "jumped")`` on the target jumps,
    ``("push",)`` on the pushes). Observations must be the arm's own (not normalised: the
    gains act on them).
    """

    def __init__(self, *args: Any, memory: tuple[str, ...] = (), **kwargs: Any):
        self.memory = _check_arm_memory(memory)
        super().__init__(*args, **kwargs)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(memory=self.memory)
        return data

    def _build_mlp_extractor(self) -> None:
        self.mlp_extractor = ArmGainExtractor(
            self.features_dim,
            self._hidden_sizes(),
            self.activation_fn,
            self.state_dependent_std,
            self.time_features,
            self.time_scaling,
            self.memory,
        )
