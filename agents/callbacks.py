"""SB3 callbacks of ``hapticgym train``: checkpoints, domain evaluation, Z-width probe.

* :class:`CheckpointCallback` — every ``train.checkpoint_freq`` steps, at a rollout boundary,
  writes ``checkpoints/ckpt_<steps>.zip`` (+ replay buffer for off-policy) and ``state.json``
  atomically; keeps the last ``train.keep_checkpoints``.
* :class:`DomainEvalCallback` — every ``eval.freq`` steps runs ``eval.episodes`` seeded episodes
  of the trained policy on a separate, unwrapped evaluation env (through
  :class:`~hapticgym.agents.wrappers.AgentPolicy`, the same path as ``hapticgym evaluate``),
  logs the domain metrics as TensorBoard scalars ``domain/<metric>`` and saves
  ``best_model.zip`` when the domain score improves (with ``eval.zwidth_gate`` > 0, only
  among evaluations whose policy holds the walls up to that K stably, see
  :func:`zwidth_gate_passed`).
* :class:`ZWidthCallback` — every ``eval.zwidth_freq`` steps probes stability on a small
  K x B grid with :mod:`hapticgym.envs.zwidth` and logs ``zwidth/max_stable_k``.
* :class:`TrainInfoCallback` — per-episode sums of the env's reward terms on the training env
  as ``train_terms/<term>``.
"""

from __future__ import annotations

import csv
import io
from abc import abstractmethod
from pathlib import Path

import numpy as np
from hapticgym.envs import zwidth as Z
from stable_baselines3.common.callbacks import BaseCallback

from .atomic import atomic_save_model, atomic_save_replay, atomic_write_json, atomic_write_text
from .config import ON_POLICY, AgentConfig
from .factories import env_contract, eval_env_kwargs, make_bare_env
from .loading import agent_factory
from .scoring import domain_score, evaluate_agent, mean_rows
from .wrappers import AgentPolicy


# ------------------------------------------------------------------------------- callbacks
class _Periodic(BaseCallback):
    """Fires at rollout ends once ``num_timesteps`` passes the next multiple of ``freq``."""

    def __init__(self, freq: int):
        super().__init__(verbose=0)
        self.freq = int(freq)
        self.next_at = None

    def _init_callback(self) -> None:
        self.next_at = (self.num_timesteps // self.freq + 1) * self.freq

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        if self.num_timesteps >= self.next_at:
            self.fire()
            self.next_at = (self.num_timesteps // self.freq + 1) * self.freq

    @abstractmethod
    def fire(self) -> None:
        """The periodic action (checkpoint, evaluation, probe)."""


class CheckpointCallback(_Periodic):
    """Atomic checkpoints at rollout boundaries + ``state.json``.

    For on-policy algorithms the rollout just collected is not yet trained on: the checkpoint
    holds the parameters before it, and a resume collects it again, so the step count of the
    resumed run equals the uninterrupted one."""

    def __init__(self, run_dir: Path, cfg, state: dict):
        super().__init__(cfg.train.checkpoint_freq)
        self.run_dir = Path(run_dir)
        self.cfg = cfg
        self.state = state
        self.keep = cfg.train.keep_checkpoints

    def fire(self) -> None:
        d = self.run_dir / "checkpoints"
        d.mkdir(parents=True, exist_ok=True)
        n = int(self.num_timesteps)
        name = f"ckpt_{n:010d}.zip"
        if self.cfg.algo not in ON_POLICY:
            atomic_save_replay(self.model, d / f"ckpt_{n:010d}_replay.pkl")
        atomic_save_model(self.model, d / name)
        self.state.update({"num_timesteps": n, "checkpoint": f"checkpoints/{name}"})
        atomic_write_json(self.run_dir / "state.json", self.state)
        old = sorted(d.glob("ckpt_*[0-9].zip"))[:-self.keep]
        for p in old:
            p.unlink(missing_ok=True)
            p.with_name(p.stem + "_replay.pkl").unlink(missing_ok=True)


class DomainEvalCallback(_Periodic):
    """Domain metrics on the separate evaluation env; ``best_model.zip`` by :func:`domain_score`."""

    def __init__(self, run_dir: Path, cfg, state: dict):
        super().__init__(cfg.eval.freq)
        self.run_dir = Path(run_dir)
        self.cfg = cfg
        self.state = state
        self.env = None

    def _evaluate(self, model) -> dict[str, float]:
        if self.env is None:
            self.env = make_bare_env(self.cfg.env.id, eval_env_kwargs(self.cfg))
        fields, preset = env_contract(self.env)
        policy = AgentPolicy(model, self.cfg.wrappers, fields, preset)
        rows = evaluate_agent(policy, self.env, self.cfg.eval.episodes, self.cfg.eval.seed)
        return mean_rows(rows)

    def fire(self, model=None) -> None:
        model = model or self.model
        m = self._evaluate(model)
        score = domain_score(m, self.cfg.wrappers.vibration_penalty)
        n = int(model.num_timesteps)
        logger = model.logger
        for k, v in m.items():
            logger.record(f"domain/{k}", v)
        logger.record("domain/score", score)
        gate = self.cfg.eval.zwidth_gate
        row = {"timesteps": n, "score": score}
        best = self.state.get("best_score")
        passed = True
        if gate > 0:
            # probed only when the score would be a new best (the probe costs ~10 s)
            if best is None or score > best:
                passed = zwidth_gate_passed(model, self.cfg, self.run_dir)
                logger.record("zwidth/gate_passed", float(passed))
                row["zwidth_gate_passed"] = int(passed)
            else:
                row["zwidth_gate_passed"] = ""
        logger.dump(n)
        self._append_csv({**row, **m})
        if gate > 0:  # the best evaluation regardless of the gate: the fallback of final()
            ub = self.state.get("best_ungated_score")
            if ub is None or score > ub:
                atomic_save_model(model, self.run_dir / "best_ungated_model.zip")
                self.state.update({"best_ungated_score": score, "best_ungated_timesteps": n})
                atomic_write_json(self.run_dir / "state.json", self.state)
        if passed and (best is None or score > best):
            atomic_save_model(model, self.run_dir / "best_model.zip")
            self.state.update({"best_score": score, "best_timesteps": n})
            atomic_write_json(self.run_dir / "state.json", self.state)

    def final(self, model) -> None:
        """Evaluate the final model too unless it was just evaluated at this step. With a
        Z-width gate that no evaluation passed, ``best_model.zip`` is the best evaluation
        regardless of the gate (``state["best_gate_passed"]`` False says so)."""
        if self.state.get("last_eval_timesteps") != int(model.num_timesteps):
            self.fire(model)
        if self.cfg.eval.zwidth_gate > 0:
            ungated = self.run_dir / "best_ungated_model.zip"
            passed = self.state.get("best_score") is not None
            if not passed and ungated.exists():
                import shutil
                shutil.copyfile(ungated, self.run_dir / "best_model.zip")
                self.state.update({"best_score": self.state["best_ungated_score"],
                                   "best_timesteps": self.state["best_ungated_timesteps"]})
            self.state["best_gate_passed"] = passed
            atomic_write_json(self.run_dir / "state.json", self.state)

    def _append_csv(self, row: dict) -> None:
        self.state["last_eval_timesteps"] = row["timesteps"]
        path = self.run_dir / "evaluations.csv"
        rows = []
        if path.exists():
            with open(path, newline="") as f:
                rows = list(csv.DictReader(f))
        rows.append({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
        keys: list[str] = []
        for r in rows:
            keys += [k for k in r if k not in keys]
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)
        atomic_write_text(path, buf.getvalue())


class ZWidthCallback(_Periodic):
    """Periodic Z-width probe of the current policy on a small K x B grid."""

    def __init__(self, run_dir: Path, cfg, state: dict):
        super().__init__(cfg.eval.zwidth_freq)
        self.run_dir = Path(run_dir)
        self.cfg = cfg

    def fire(self) -> None:
        res = zwidth_probe(self.model, self.cfg, self.run_dir)
        for k, v in res.items():
            self.model.logger.record(f"zwidth/{k}", v)
        self.model.logger.dump(int(self.num_timesteps))


def zwidth_probe(model, cfg: AgentConfig, run_dir: Path) -> dict[str, float]:
    """Z-width of the current model on the small grid ``eval.zwidth_stiffness`` x
    ``eval.zwidth_damping`` (both stability tests, in this process) with
    :mod:`hapticgym.envs.zwidth`; returns max stable K at B = 0 and the stable share."""
    preset = cfg.env.kwargs.get("preset", "rossa_loadcell")
    tmp = Path(run_dir) / "zwidth_probe_model.zip"
    atomic_save_model(model, tmp)
    jobs = Z.grid_jobs(str(tmp), preset, cfg.eval.zwidth_stiffness, cfg.eval.zwidth_damping,
                       factory=agent_factory)
    res = Z.run_jobs(jobs, max_workers=1)
    smap = Z.stability_map(res)
    return {"max_stable_k": float(Z.max_stable_k(smap, 0.0)),
            "stable_share": float(np.mean(list(smap.values()))) if smap else float("nan")}


def zwidth_gate_passed(model, cfg: AgentConfig, run_dir: Path) -> bool:
    """Whether the current model holds every wall ``K <= eval.zwidth_gate`` of
    ``eval.zwidth_stiffness`` stably at B = 0 (both Z-width tests, :mod:`hapticgym.envs.zwidth`,
    in this process), i.e. max stable K >= the gate on that grid. Stops at the first
    unstable K (the softest first)."""
    preset = cfg.env.kwargs.get("preset", "rossa_loadcell")
    tmp = Path(run_dir) / "zwidth_probe_model.zip"
    atomic_save_model(model, tmp)
    for k in sorted(k for k in cfg.eval.zwidth_stiffness if k <= cfg.eval.zwidth_gate):
        jobs = Z.grid_jobs(str(tmp), preset, (k,), (0.0,), factory=agent_factory)
        if not all(r["stable"] for r in Z.run_jobs(jobs, max_workers=1)):
            return False
    return True


class TrainInfoCallback(BaseCallback):
    """Per-episode sums of the training env's reward terms (``train_terms/<term>``, from the
    env's ``info["episode_sums"]`` on the last step; ActionRepeat passes the last info on)."""

    def __init__(self):
        super().__init__(verbose=0)

    def _on_step(self) -> bool:
        infos = self.locals.get("infos", [])
        dones = self.locals.get("dones", np.zeros(len(infos), bool))
        for i, info in enumerate(infos):
            sums = info.get("episode_sums")
            if dones[i] and isinstance(sums, dict):
                for k, v in sums.items():
                    self.logger.record_mean(f"train_terms/{k}", float(v))
        return True

