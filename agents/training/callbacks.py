"""The SB3 callbacks of a training run, and the stop that a signal asks for.

Importing this module imports stable-baselines3. Each callback takes the :class:`TrainingRun`
(``agents.training.run``) it serves as ``run``, and uses only its public methods.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

from agents.ppo import PPOAgent
from agents.rollouts import has_native_vector_env, make_vec_env, run_episodes
from agents.training.bars import TRAINING_EVAL_SEED, summarise
from agents.training.files import CURVE_COLUMNS
from agents.training.imitation import ACTOR_PARAMETER_PREFIXES


class MetricsEvalCallback(BaseCallback):
    """Deterministic evaluation every ``eval_freq`` steps: TensorBoard ``eval/*`` + CSV."""

    def __init__(self, run: Any, eval_freq: int, episodes: int):
        super().__init__()
        self.run, self.eval_freq, self.episodes = run, eval_freq, episodes
        self.next_eval = 0
        self._venv = None

    def _on_training_start(self) -> None:
        done = self.model.num_timesteps
        self.next_eval = (done // self.eval_freq) * self.eval_freq
        if done > 0:
            self.next_eval += self.eval_freq

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_eval:
            self.next_eval += self.eval_freq
            self.evaluate()
        return True

    def evaluate(self) -> dict[str, float]:
        """Run the periodic evaluation now: log ``eval/*``, append a row to the curve."""
        run = self.run
        if self._venv is None:
            copies = self.episodes if has_native_vector_env(run.env_id) else min(self.episodes, 8)
            self._venv = make_vec_env(run.env_id, copies, env_kwargs=run.env_kwargs)
        agent = PPOAgent(
            self.model,
            run.normalizer(),
            run.env_id,
            run.env_kwargs,
            env_wrapper=run.hyperparams.get("env_wrapper"),
        )
        records = run_episodes(
            agent, run.env_id, self.episodes, TRAINING_EVAL_SEED, venv=self._venv
        )
        summary = summarise(records)
        for key in CURVE_COLUMNS[1:-1]:
            self.logger.record(f"eval/{key}", summary[key])
        ratio = summary["cost_ratio_name"]
        self.logger.record(f"eval/{ratio}", summary[ratio])
        self.logger.dump(self.num_timesteps)
        row = {"steps": self.num_timesteps, **summary, "wall_time": run.wall_time()}
        run.append_curve(row)
        return summary

    def close(self) -> None:
        """Close the evaluation's VecEnv (built again by the next :meth:`evaluate`)."""
        if self._venv is not None:
            self._venv.close()
            self._venv = None

    def _on_training_end(self) -> None:
        self.close()


class CheckpointCallback(BaseCallback):
    """Model + VecNormalize statistics every ``freq`` steps (atomic), keeping the last few."""

    def __init__(self, run: Any, freq: int):
        super().__init__()
        self.run, self.freq = run, freq
        self.next_save = 0

    def _on_training_start(self) -> None:
        self.next_save = (self.model.num_timesteps // self.freq + 1) * self.freq

    def _on_step(self) -> bool:
        if self.num_timesteps >= self.next_save:
            self.next_save += self.freq
            self.run.save_checkpoint()
        return True


class CriticWarmupCallback(BaseCallback):
    """Only the value function learns until ``until`` steps (a warm-started actor is kept
    while the fresh critic catches up); SB3 skips parameters without gradients."""

    def __init__(self, until: int):
        super().__init__()
        self.until = int(until)

    def _set(self) -> None:
        train_actor = self.model.num_timesteps >= self.until
        for name, parameter in self.model.policy.named_parameters():
            if name == "log_std" or name.startswith(ACTOR_PARAMETER_PREFIXES):
                parameter.requires_grad_(train_actor)

    def _on_training_start(self) -> None:
        self._set()

    def _on_rollout_end(self) -> None:
        self._set()

    def _on_step(self) -> bool:
        return True


class StopRequest:
    """A stop asked for by a signal: the first sets ``requested`` (:class:`StopOnRequestCallback`
    then ends SB3's ``learn`` at the next step), a second raises ``KeyboardInterrupt``."""

    def __init__(self) -> None:
        self.requested = False

    def _handle(self, signum, frame) -> None:
        if self.requested:
            raise KeyboardInterrupt
        self.requested = True
        # os.write, not print: the signal may come while the program writes to stderr (the
        # progress bar), and a buffered stream refuses a reentrant write
        os.write(2, b"stopping at the next step (again to stop now)\n")

    @contextlib.contextmanager
    def handling(self, *signums: int):
        """Install the handler for ``signums`` (main thread only; elsewhere a no-op)."""
        if threading.current_thread() is not threading.main_thread():
            yield
            return
        previous = {signum: signal.getsignal(signum) for signum in signums}
        for signum in signums:
            signal.signal(signum, self._handle)
        try:
            yield
        finally:
            for signum, handler in previous.items():
                signal.signal(signum, handler)


class StopOnRequestCallback(BaseCallback):
    """Ends training at the next step once ``stop`` (a :class:`StopRequest`) is requested."""

    def __init__(self, stop: StopRequest):
        super().__init__()
        self.stop = stop

    def _on_step(self) -> bool:
        return not self.stop.requested
