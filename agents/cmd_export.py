"""``hapticgym export``: a trained partitioner (a run directory or ``zoo:NAME``) as files for a
device controller: ``policy.onnx``, dependency-free C99 ``policy.h``/``policy.c``, ``spec.json``
and ``README.md`` (observation fields and units, action, control rate, state to reset).

The observation scaling, history, action repeat and partition parameterization are folded in:
the controller feeds its raw measured fields and gets the brake and motor commands. By default
the export is checked: the SB3 policy (through its wrappers) runs on the run's evaluation env
for ``--check-ticks`` control ticks, ONNX (onnxruntime) and the C function (compiled with
``cc -O2``) replay the recorded observations and must agree to 1e-5; per-tick times of both are
written to ``check.json`` and the README."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hapticgym.envs.errors import ConfigError, UsageError

from . import zoo


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("export", help="export a trained partitioner to ONNX and C",
                       description=__doc__)
    p.add_argument("--policy", required=True, metavar="RUN_DIR|zoo:NAME",
                   help="training run directory (config.yaml + best_model.zip) or zoo:NAME")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder")
    p.add_argument("--check-ticks", type=int, default=10_000,
                   help="recorded control ticks for the ONNX/C check (default %(default)s; "
                        "0 = no check)")
    p.add_argument("--seed", type=int, default=0, help="first episode seed of the recording")
    return p


def run(args) -> int:
    if args.check_ticks < 0:
        raise UsageError(f"--check-ticks: must be >= 0, got {args.check_ticks}")
    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise UsageError(f"--out: {args.out} exists and is not a folder")
    spec = zoo.resolve(args.policy)
    path = Path(spec)
    if not path.exists():
        raise ConfigError(f"--policy: {spec}: no such run directory")
    run_dir = path if path.is_dir() else path.parent
    if (run_dir / "vecnormalize.pkl").exists():
        raise ConfigError(f"{run_dir}: VecNormalize statistics are not supported by the export")
    try:
        import onnx  # noqa: F401
        import onnxruntime  # noqa: F401
    except ImportError as exc:
        raise ConfigError(f"export: needs {exc.name} (pip install 'hapticgym[rl]')") from None
    import torch

    from .export import export
    from .factories import eval_env_kwargs, make_bare_env
    from .loading import load_agent
    from .rundir import load_run_config

    torch.set_num_threads(1)
    cfg = load_run_config(run_dir)
    env = make_bare_env(cfg.env.id, eval_env_kwargs(cfg))
    agent = load_agent(path, env)
    name = args.policy[len(zoo.PREFIX):] if zoo.is_zoo(args.policy) else run_dir.name
    out = Path(args.out)
    check = export(agent, env.unwrapped.preset, cfg.algo, name, out, args.policy,
                   env=env if args.check_ticks else None, n_check=args.check_ticks or 1,
                   check_seed=args.seed)
    env.close()
    print(f"hapticgym export — {args.policy} ({cfg.algo}, {env.unwrapped.preset.name}) -> {out}")
    info = json.loads((out / "spec.json").read_text())
    print(f"  obs inputs: {', '.join(info['obs_inputs'])}"
          + (f"; kept in the state: {', '.join(info['fed_back'])}" if info["fed_back"] else ""))
    if check:
        print(f"  check on {check['ticks']} ticks ({check['episodes']} episodes): max abs diff "
              f"ONNX {check['max_abs_diff_onnx']:.3g}, C {check['max_abs_diff_c']:.3g} "
              f"(tolerance {check['tolerance']:g})")
        print(f"  per tick: C {check['c_step_us']:.3g} µs (mean), decision ticks "
              f"{check['c_decision_tick_us']:.3g} µs (fastest 200-tick run "
              f"{check['c_decision_tick_best_us']:.3g} µs); onnxruntime (session.run from "
              f"Python) {check['onnxruntime_run_us']:.3g} µs")
    print(f"wrote {', '.join(str(out / f) for f in ('policy.onnx', 'policy.h', 'policy.c', 'spec.json', 'README.md'))}")
    return 0
