"""PPO training of the suite's tasks: hyperparameters, run folders, callbacks, evaluation.

A run folder (``scripts/train.py --out DIR``) holds::

    model.zip            the final PPO model (SB3 zip; a pickle: load only trusted files)
    vecnormalize.pkl     its VecNormalize statistics (obs and/or reward running moments)
    config.yml           env id, preset, seed, total steps and the hyperparameters as written
    command.txt          the command line; git_revision.txt: ``git describe``-like revision
    curve.csv            periodic deterministic evaluation: steps, jerk_ratio, endpoint_error,
                         success, return, ... (medians of the episodes; success, return: means)
    imitation.json       with ``imitate``: the behaviour cloning before PPO (teacher, samples,
                         final loss, the commands' variance, wall time)
    training.json        steps done, wall time, steps per second, finished or interrupted,
                         and the machine (CPU, cores, torch's kernel set and threads, versions)
    evaluation.json      the benchmark bars on held-out episodes (:func:`evaluate_bars`)
    checkpoints/step_N/  model.zip + vecnormalize.pkl every ``checkpoint_freq`` steps (and on
                         Ctrl-C / SIGTERM), each a loadable run folder for ``agents.make``
    tb/                  TensorBoard logs (``eval/*`` holds the task's own metrics)

Every file is written atomically (temp file in the same folder + ``os.replace``), so a run
stopped at any moment leaves only complete files. :func:`train` checks everything first
(:func:`prepare_run`: nothing written on a refusal), never trains into a folder that holds
files unless it resumes that run or replaces it (``force``), creates a new run's folder when
training starts and removes it again if the run stops before it saves a model
(:func:`execute`). Hyperparameters come from ``hyperparams/ppo.yml`` (the rl-baselines3-zoo
blocks) with the project's options from ``hyperparams/recipes.yml`` merged over them
(:func:`load_hyperparams`).

The modules, one job each::

    hyperparams   the YAML blocks, presets, PPO's arguments, the checks of a block
    plan          RunPlan and prepare_run: what a command will do, checked before any write
    launch        execute, train and export_reference
    run           TrainingRun: one run in its folder (build, learn, checkpoint, save)
    model         the PPO model of a run: a new one (warm started) or a resumed one
    callbacks     the SB3 callbacks (periodic evaluation, checkpoints, critic warm-up, stop)
    bars          the benchmark bars, evaluation.json and the tables of the bars
    init_from     warm starts: parameters and statistics from another run
    imitation     imitate: behaviour cloning of a baseline agent before PPO
    files         the run folder's JSON and curve.csv, written atomically (agents.io)
    provenance    the git revision and the machine a run records

Paths and file names are ``agents.paths``'s, the zoo's value formats ``agents.zoo_format``'s
and the batched episodes ``agents.rollouts``'s; this package re-exports the names its users
import from it. Importing it does not import stable-baselines3 or torch
(``agents.training.callbacks`` does).
"""

from agents.paths import (
    CONFIG_FILE,
    CURVE_FILE,
    DATA_ROOT,
    HYPERPARAMS_PATH,
    IMITATION_FILE,
    INSTALLED,
    MODEL_FILE,
    MODELS_DIR,
    OUTPUT_ROOT,
    RECIPES_PATH,
    ROOT,
    STATS_FILE,
    creatable_problem,
    env_name,
    latest_checkpoint,
    runs_dir,
)
from agents.rollouts import baseline_records, has_native_vector_env, make_vec_env, run_episodes
from agents.training.bars import (
    ANALYTIC_PEAK_SPEED_RATIO,
    BENCHMARK_SEED,
    HUMAN_PEAK_SPEED_RATIO,
    TRAINING_EVAL_SEED,
    bars_for,
    bars_table,
    cost_order_table,
    cost_ratio_name,
    evaluate_bars,
    preset_bars,
    summarise,
    summarise_seeds,
)
from agents.training.files import CURVE_COLUMNS, read_curve
from agents.training.hyperparams import (
    MAX_EVAL_EPISODES,
    MAX_SEED,
    MAX_STEPS,
    PROJECT_KEYS,
    RUN_KEYS,
    STEPS_TEXT,
    WarmupSchedule,
    check_hyperparams,
    load_hyperparams,
    ppo_arguments,
    presets,
)
from agents.training.imitation import (
    ACTOR_PARAMETER_PREFIXES,
    IMITATION_DEFAULTS,
    IMITATION_RATE,
    IMITATION_SEED,
    imitate,
    imitation_data,
    imitation_options,
)
from agents.training.init_from import action_scale_of, warm_start, warm_start_statistics
from agents.training.launch import execute, export_reference, train
from agents.training.plan import RunPlan, env_ids, prepare_run
from agents.training.provenance import git_revision, machine_info
from agents.training.run import TrainingRun
from agents.zoo_format import parse_normalize, parse_policy_kwargs, parse_schedule, resolve_policy

__all__ = [
    "ACTOR_PARAMETER_PREFIXES",
    "ANALYTIC_PEAK_SPEED_RATIO",
    "BENCHMARK_SEED",
    "CONFIG_FILE",
    "CURVE_COLUMNS",
    "CURVE_FILE",
    "DATA_ROOT",
    "HUMAN_PEAK_SPEED_RATIO",
    "HYPERPARAMS_PATH",
    "IMITATION_DEFAULTS",
    "IMITATION_FILE",
    "IMITATION_RATE",
    "IMITATION_SEED",
    "INSTALLED",
    "MAX_EVAL_EPISODES",
    "MAX_SEED",
    "MAX_STEPS",
    "MODELS_DIR",
    "MODEL_FILE",
    "OUTPUT_ROOT",
    "PROJECT_KEYS",
    "RECIPES_PATH",
    "ROOT",
    "RUN_KEYS",
    "RunPlan",
    "STATS_FILE",
    "STEPS_TEXT",
    "TRAINING_EVAL_SEED",
    "TrainingRun",
    "WarmupSchedule",
    "action_scale_of",
    "bars_for",
    "bars_table",
    "baseline_records",
    "check_hyperparams",
    "cost_order_table",
    "cost_ratio_name",
    "creatable_problem",
    "env_ids",
    "env_name",
    "evaluate_bars",
    "execute",
    "export_reference",
    "git_revision",
    "has_native_vector_env",
    "imitate",
    "imitation_data",
    "imitation_options",
    "latest_checkpoint",
    "load_hyperparams",
    "machine_info",
    "make_vec_env",
    "parse_normalize",
    "parse_policy_kwargs",
    "parse_schedule",
    "ppo_arguments",
    "prepare_run",
    "preset_bars",
    "presets",
    "read_curve",
    "resolve_policy",
    "run_episodes",
    "runs_dir",
    "summarise",
    "summarise_seeds",
    "train",
    "warm_start",
    "warm_start_statistics",
]
