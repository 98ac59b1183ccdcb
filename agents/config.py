"""Agent configs: ``configs/agents/*.yaml`` validated into typed objects.

One YAML file describes one training run: the algorithm and its hyperparameters, the policy
network (structured YAML — no Python source is ever evaluated), the environment id and kwargs,
the wrappers (see :mod:`hapticgym.agents.wrappers`), and the training/evaluation schedule.
Every mistake (unknown key, wrong type, value out of range) raises one
:class:`~hapticgym.envs.validation.ConfigError` whose message names the file and the key.

Example (see ``configs/agents/`` for complete, commented files)::

    algo: ppo
    env:
      id: hapticgym/HybridWall-v0
      kwargs: {preset: rossa_loadcell}
    algo_kwargs: {learning_rate: 3.0e-4, n_steps: 2048}
    policy_kwargs: {net_arch: [64, 64], activation_fn: tanh}
    wrappers: {action: {mode: brake_fraction}, scale_obs: true, history: 4}
    train: {total_timesteps: 200000, seed: 0}
    eval: {episodes: 5, seed: 10000, env_kwargs: {}}
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hapticgym.envs.presets import load_yaml
from hapticgym.envs.validation import ConfigError, as_mapping, build, param

ALGOS = ("ppo", "sac", "td3", "tqc", "recurrent_ppo")
ON_POLICY = ("ppo", "recurrent_ppo")
ACTIVATIONS = ("tanh", "relu", "elu", "leaky_relu", "gelu", "silu")


# ------------------------------------------------------------------- algorithm hyperparameters
@dataclass(frozen=True)
class _Common:
    learning_rate: float = param(3e-4, "", 0.0, 1.0, "optimizer step size", lo_open=True)
    lr_schedule: str = param("constant", choices=("constant", "linear"),
                             src="linear: decays to 0 over total_timesteps")
    gamma: float = param(0.99, "", 0.0, 1.0, "discount per env step")
    use_sde: bool = param(False, src="generalized state-dependent exploration")
    sde_sample_freq: int = param(-1, "steps", -1, 10**9)


@dataclass(frozen=True)
class PPOParams(_Common):
    n_steps: int = param(2048, "steps", 2, 10**8, "rollout length per env")
    batch_size: int = param(64, "", 2, 10**8)
    n_epochs: int = param(10, "", 1, 1000)
    gae_lambda: float = param(0.95, "", 0.0, 1.0)
    clip_range: float = param(0.2, "", 0.0, 10.0, lo_open=True)
    ent_coef: float = param(0.0, "", 0.0, 10.0)
    vf_coef: float = param(0.5, "", 0.0, 10.0)
    max_grad_norm: float = param(0.5, "", 0.0, 1e6, lo_open=True)
    target_kl: float = param(0.0, "", 0.0, 10.0, "0 = no early stop")
    normalize_advantage: bool = param(True)


@dataclass(frozen=True)
class _OffPolicy(_Common):
    buffer_size: int = param(1_000_000, "transitions", 1, 10**9)
    learning_starts: int = param(100, "steps", 0, 10**9)
    batch_size: int = param(256, "", 1, 10**7)
    tau: float = param(0.005, "", 0.0, 1.0, "target network soft update", lo_open=True)
    train_freq: int = param(1, "steps", 1, 10**7)
    gradient_steps: int = param(1, "", -1, 10**6, "-1 = as many as env steps")


@dataclass(frozen=True)
class SACParams(_OffPolicy):
    ent_coef: str = param("auto", src="'auto', 'auto_<init>' or a fixed number")
    target_entropy: str = param("auto", src="'auto' or a number")

    def check(self, where: str) -> None:
        _check_entropy(where, "ent_coef", self.ent_coef)
        _check_entropy(where, "target_entropy", self.target_entropy)


@dataclass(frozen=True)
class TQCParams(SACParams):
    top_quantiles_to_drop_per_net: int = param(2, "", 0, 1000)


@dataclass(frozen=True)
class TD3Params(_OffPolicy):
    policy_delay: int = param(2, "", 1, 1000)
    target_policy_noise: float = param(0.2, "", 0.0, 10.0)
    target_noise_clip: float = param(0.5, "", 0.0, 10.0)
    action_noise: str = param("normal", choices=("none", "normal", "ornstein_uhlenbeck"))
    action_noise_sigma: float = param(0.1, "", 0.0, 10.0, "std of the exploration noise")


@dataclass(frozen=True)
class RecurrentPPOParams(PPOParams):
    pass


ALGO_PARAMS: dict[str, type] = {"ppo": PPOParams, "sac": SACParams, "td3": TD3Params,
                                "tqc": TQCParams, "recurrent_ppo": RecurrentPPOParams}


def _check_entropy(where: str, key: str, value: str) -> None:
    v = value.removeprefix("auto_")
    if value == "auto":
        return
    try:
        x = float(v)  # a numeric literal, never eval
    except ValueError:
        raise ConfigError(f"{where}: {key}: expected 'auto', 'auto_<number>' or a number, "
                          f"got {value!r}") from None
    if not math.isfinite(x) or (key == "ent_coef" and x <= 0):
        raise ConfigError(f"{where}: {key}: must be a finite number > 0, got {value!r}")


# --------------------------------------------------------------------------- policy network
@dataclass(frozen=True)
class PolicyParams:
    """Structured ``policy_kwargs``; empty lists / 0 mean "the algorithm's default"."""

    net_arch: tuple[int, ...] = param((), "units", 1, 4096, "hidden layers shared spec")
    pi: tuple[int, ...] = param((), "units", 1, 4096, "actor layers (overrides net_arch)")
    vf: tuple[int, ...] = param((), "units", 1, 4096, "value layers (on-policy)")
    qf: tuple[int, ...] = param((), "units", 1, 4096, "critic layers (off-policy)")
    activation_fn: str = param("tanh", choices=ACTIVATIONS)
    log_std_init: float = param(0.0, "", -20.0, 5.0, "initial log std (PPO/SAC)")
    ortho_init: bool = param(True, src="orthogonal init (on-policy)")
    n_critics: int = param(0, "", 0, 20, "critics (SAC/TD3/TQC); 0 = default")
    n_quantiles: int = param(0, "", 0, 1000, "quantiles per critic (TQC); 0 = default")
    lstm_hidden_size: int = param(0, "", 0, 4096, "LSTM units (recurrent_ppo); 0 = default")
    n_lstm_layers: int = param(0, "", 0, 16, "LSTM layers (recurrent_ppo); 0 = default")


# ----------------------------------------------------------------------------------- wrappers
@dataclass(frozen=True)
class ActionParams:
    """Action parameterization (see :class:`hapticgym.agents.wrappers.PartitionAction`)."""

    mode: str = param("raw", choices=("raw", "brake_fraction", "baseline_residual"),
                      src="raw: env action; brake_fraction: a0 -> share of |tau_d| to the "
                      "brake; baseline_residual: baseline's action + residual_scale * a")
    baseline: str = param("loadcell_deltaF", src="baseline_residual: the published partitioner")
    motor: str = param("complement", choices=("complement", "residual", "contact_residual"),
                       src="brake_fraction: motor = (1-f) tau_d (+ a1 * residual_scale; "
                       "contact_residual: only while tau_d != 0, so no motor torque in free "
                       "space)")
    residual_scale: float = param(0.2, "", 0.0, 2.0, "residual share of the action range")
    residual_motor_scale: float | None = param(None, "", 0.0, 2.0, "baseline_residual: the "
                                               "motor residual's scale (None: residual_scale)")
    residual_brake_max: float | None = param(None, "", 0.0, 3.0, "baseline_residual relative: "
                                             "the largest factor on the baseline's brake "
                                             "request (None: 1 + residual_scale; 1: the agent "
                                             "only weakens the brake)")
    residual_form: str = param("absolute", choices=("absolute", "relative"),
                               src="baseline_residual: absolute: baseline's action + "
                               "residual_scale * a; relative: the baseline's brake request x (1 +"
                               " residual_scale * a0), its motor command x clip(1 + "
                               "residual_motor_scale * a1, 0, 1): it never holds a brake the "
                               "baseline released nor makes the motor stronger")
    measured_brake: bool = param(False, src="motor = tau_d - measured brake torque (needs the "
                                 "brake torque sensor in the observation)")
    brake_gate: str = param("none", choices=("none", "feasible", "outward"),
                            src="brake_fraction: feasible: every tick the brake request is "
                            "zero unless the measured brake torque has tau_d's sign (or is zero "
                            "while the user moves against tau_d), Dills et al. §I.B; needs the "
                            "brake torque sensor. outward: zero once the encoder says the handle "
                            "has moved out of the object by more than release_distance since it "
                            "last moved in")
    release_distance: float = param(1e-3, "rad", 0.0, 0.1, "brake_gate outward: the outward "
                                    "travel that releases the brake")


@dataclass(frozen=True)
class CurriculumParams:
    """Stiffness curriculum: soft walls first, the full range after ``steps`` env steps."""

    steps: int = param(0, "steps", 0, 10**9, "0 = no curriculum")
    start_fraction: float = param(0.3, "", 0.0, 1.0, "share of the range used at step 0")


@dataclass(frozen=True)
class WrapperParams:
    """Applied in this fixed order: action -> vibration_penalty -> curriculum ->
    action_repeat -> scale_obs -> history."""

    action: ActionParams = field(default_factory=ActionParams)
    vibration_penalty: float = param(0.0, "", 0.0, 1e3, "training-reward weight of the "
                                     "squared torque increment (0 = off)")
    action_repeat: int = param(1, "ticks", 1, 100, "hold each action for k control ticks")
    scale_obs: bool = param(True, src="divide each SI field by its device scale")
    history: int = param(1, "frames", 1, 64, "stack the last n observations (1 = none)")
    curriculum: CurriculumParams = field(default_factory=CurriculumParams)


# ----------------------------------------------------------------------------------- schedule
@dataclass(frozen=True)
class EnvSection:
    id: str = param("hapticgym/HybridWall-v0", src="registered Gymnasium id")
    kwargs: dict = field(default_factory=dict)
    n_envs: int = param(1, "", 1, 65536, "parallel training envs (DummyVecEnv: at most 64; "
                        "batched: any)")
    batched: bool = param(False, src="step the n_envs envs on the batched engine "
                          "(docs/batched.md) instead of a DummyVecEnv")


@dataclass(frozen=True)
class TrainParams:
    total_timesteps: int = param(100_000, "steps", 1, 10**10)
    seed: int = param(0, "", 0, 2**31 - 1)
    checkpoint_freq: int = param(10_000, "steps", 1, 10**10)
    keep_checkpoints: int = param(2, "", 1, 1000)
    torch_threads: int = param(1, "", 1, 64, "torch.set_num_threads (shared machine)")
    progress_bar: bool = param(True)
    log_interval: int = param(1, "", 1, 10**6)


@dataclass(frozen=True)
class EvalParams:
    """The separate evaluation env that picks ``best_model.zip`` by the domain score."""

    freq: int = param(10_000, "steps", 1, 10**10, "evaluate every N env steps")
    episodes: int = param(5, "", 1, 10**4)
    seed: int = param(100_000, "", 0, 2**31 - 1, "eval episodes use seed, seed+1, ...")
    env_kwargs: dict = field(default_factory=dict)
    zwidth_freq: int = param(0, "steps", 0, 10**10, "Z-width probe every N steps (0 = off)")
    zwidth_stiffness: tuple[float, ...] = param((0.5, 2.0, 8.0), "N·m/rad", 0.0, 1e7)
    zwidth_damping: tuple[float, ...] = param((0.0,), "N·m·s/rad", -10.0, 10.0)
    zwidth_gate: float = param(0.0, "N·m/rad", 0.0, 1e7,
                               "model selection: an evaluation may become best_model.zip only "
                               "if the policy holds every wall K <= zwidth_gate of "
                               "zwidth_stiffness stably at B = 0 (Z-width tests; 0 = off)")


@dataclass(frozen=True)
class HeldoutParams:
    """The held-out test set: env kwargs merged over ``env.kwargs`` (users, speeds and
    stiffnesses outside the training ranges), never used for training or model selection."""

    env_kwargs: dict = field(default_factory=dict)
    episodes: int = param(20, "", 1, 10**5)
    seed: int = param(900_000, "", 0, 2**31 - 1, "held-out episodes use seed, seed+1, ...")


@dataclass(frozen=True)
class AgentConfig:
    algo: str = param("ppo", choices=ALGOS)
    description: str = param("")
    env: EnvSection = field(default_factory=EnvSection)
    algo_kwargs: Any = None  # the algorithm's params dataclass (built by load_config)
    policy_kwargs: PolicyParams = field(default_factory=PolicyParams)
    wrappers: WrapperParams = field(default_factory=WrapperParams)
    train: TrainParams = field(default_factory=TrainParams)
    eval: EvalParams = field(default_factory=EvalParams)
    heldout: HeldoutParams = field(default_factory=HeldoutParams)

    def check(self, where: str) -> None:
        a, p = self.algo, self.policy_kwargs
        if a not in ("recurrent_ppo",) and (p.lstm_hidden_size or p.n_lstm_layers):
            raise ConfigError(f"{where}: policy_kwargs: lstm_hidden_size: only for recurrent_ppo")
        if a in ON_POLICY and (p.qf or p.n_critics or p.n_quantiles):
            raise ConfigError(f"{where}: policy_kwargs: qf/n_critics/n_quantiles: only for "
                              f"off-policy algorithms, not {a}")
        if a not in ON_POLICY and p.vf:
            raise ConfigError(f"{where}: policy_kwargs: vf: only for on-policy algorithms")
        if a != "tqc" and p.n_quantiles:
            raise ConfigError(f"{where}: policy_kwargs: n_quantiles: only for tqc")
        if a == "td3" and p.log_std_init != 0.0:
            raise ConfigError(f"{where}: policy_kwargs: log_std_init: not used by td3")
        if self.env.n_envs > 64 and not self.env.batched:
            raise ConfigError(f"{where}: env: n_envs: at most 64 without env.batched: true, "
                              f"got {self.env.n_envs}")
        if self.env.batched:
            from hapticgym.envs.registration import ENVS
            if self.env.id not in ENVS:
                raise ConfigError(f"{where}: env: batched: only for the hybrid env ids "
                                  f"({', '.join(ENVS)}), got {self.env.id!r}")
        act = self.wrappers.action
        if act.mode != "brake_fraction" and (act.measured_brake or act.motor != "complement"
                                             or act.brake_gate != "none"):
            raise ConfigError(f"{where}: wrappers: action: motor/measured_brake/brake_gate apply "
                              f"to mode brake_fraction, not {act.mode}")
        if act.residual_brake_max is not None and not (act.mode == "baseline_residual"
                                                       and act.residual_form == "relative"):
            raise ConfigError(f"{where}: wrappers: action: residual_brake_max applies to mode "
                              f"baseline_residual with residual_form relative, not "
                              f"{act.mode}/{act.residual_form}")
        g = self.eval.zwidth_gate
        if g > 0 and not any(k <= g for k in self.eval.zwidth_stiffness):
            raise ConfigError(f"{where}: eval: zwidth_gate: no zwidth_stiffness at or below "
                              f"{g} to test")
        hp = self.algo_kwargs
        rollout = hp.n_steps * self.env.n_envs if a in ON_POLICY and hp is not None else 0
        if rollout and rollout % hp.batch_size:
            raise ConfigError(f"{where}: algo_kwargs: batch_size: must divide n_steps x "
                              f"n_envs = {rollout}, got {hp.batch_size}")


_PLAIN = (str, int, float, bool, type(None))


def _check_plain(where: str, key: str, value: Any) -> Any:
    """Env kwargs are plain YAML data (scalars, lists, mappings with string keys)."""
    if isinstance(value, _PLAIN):
        if isinstance(value, float) and not math.isfinite(value):
            raise ConfigError(f"{where}: {key}: must be finite, got {value}")
        return value
    if isinstance(value, (list, tuple)):
        return [_check_plain(where, f"{key}[{i}]", v) for i, v in enumerate(value)]
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ConfigError(f"{where}: {key}: keys must be strings, got {k!r}")
            out[k] = _check_plain(where, f"{key}.{k}", v)
        return out
    raise ConfigError(f"{where}: {key}: expected plain YAML data, got {type(value).__name__}")


def config_from_mapping(data: Mapping[str, Any], where: str) -> AgentConfig:
    """Validate a plain mapping (e.g. from YAML) into an :class:`AgentConfig`."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{where}: expected a mapping of keys at top level")
    data = dict(data)
    algo = data.get("algo", "ppo")
    if algo not in ALGOS:
        raise ConfigError(f"{where}: algo: must be one of {', '.join(ALGOS)}, got {algo!r}")
    hp = data.pop("algo_kwargs", None) or {}
    if not isinstance(hp, Mapping):
        raise ConfigError(f"{where}: algo_kwargs: expected a mapping, got {hp!r}")
    hp = dict(hp)
    for k in ("ent_coef", "target_entropy"):  # numbers allowed for SAC/TQC, kept as text
        if algo in ("sac", "tqc") and isinstance(hp.get(k), (int, float)) \
                and not isinstance(hp.get(k), bool):
            hp[k] = repr(float(hp[k]))
    params = build(ALGO_PARAMS[algo], hp, f"{where}: algo_kwargs")
    env = data.get("env", {}) or {}
    ev = data.get("eval", {}) or {}
    ho = data.get("heldout", {}) or {}
    for sect, sub, name in ((env, "kwargs", "env"), (ev, "env_kwargs", "eval"),
                            (ho, "env_kwargs", "heldout")):
        if isinstance(sect, Mapping) and sub in sect:
            if not isinstance(sect[sub], Mapping):
                raise ConfigError(f"{where}: {name}: {sub}: expected a mapping, got {sect[sub]!r}")
            _check_plain(where, f"{name}.{sub}", sect[sub])
    cfg = build(AgentConfig, data, where)
    cfg = dataclasses.replace(cfg, algo_kwargs=params)
    cfg.check(where)
    return cfg


def load_config(path: str | Path, overrides: Mapping[str, Any] | None = None) -> AgentConfig:
    """Load and validate an agent YAML file; ``overrides`` maps a dotted key ('section.key',
    'wrappers.action.mode') to a value."""
    path = Path(path)
    if not path.exists():
        raise ConfigError(f"{path}: no such agent config")
    data = load_yaml(path)
    for dotted, value in (overrides or {}).items():
        *sects, key = dotted.split(".")
        if not sects or not all(sects) or not key:
            raise ConfigError(f"{path}: override {dotted!r}: expected SECTION.KEY[.KEY...]")
        sub = data
        for i, sect in enumerate(sects):
            sub = sub.setdefault(sect, {})
            if not isinstance(sub, dict):
                raise ConfigError(f"{path}: {'.'.join(sects[:i + 1])}: expected a mapping, "
                                  f"got {sub!r}")
        sub[key] = value
    return config_from_mapping(data, str(path))


def config_to_mapping(cfg: AgentConfig) -> dict[str, Any]:
    """The resolved config as plain YAML data (what the run directory's config.yaml holds)."""
    out = as_mapping(dataclasses.replace(cfg, algo_kwargs=None))
    out["algo_kwargs"] = as_mapping(cfg.algo_kwargs)
    order = ("algo", "description", "env", "algo_kwargs", "policy_kwargs", "wrappers", "train",
             "eval", "heldout")
    return {k: out[k] for k in order}
