"""``hapticgym zoo``: list the trained partitioners shipped with the package (the model zoo)
and their cards: config, preset, seed, training budget, held-out metrics, the command that
reproduces each. Use one as ``--policy zoo:NAME`` (evaluate, zwidth, export) or
``--include-agents zoo`` (leaderboard). Loading a model file runs pickled code: only zoo files
or one's own runs."""

from __future__ import annotations

import argparse

from . import zoo


def add_parser(sub) -> argparse.ArgumentParser:
    p = sub.add_parser("zoo", help="list the shipped trained partitioners (model zoo)",
                       description=__doc__)
    p.add_argument("name", nargs="?", default=None, help="show one model's full card")
    return p


def run(args) -> int:
    if args.name is not None:
        zoo.zoo_dir(args.name)  # unknown name -> one-line error
        print((zoo.zoo_dir(args.name) / "card.yaml").read_text().rstrip())
        return 0
    names = zoo.zoo_names()
    print(f"{'name':<26}{'preset':<16}{'sensors':<9}{'config':<22}{'steps':>9}"
          f"{'held-out return':>17}")
    for n in names:
        c = zoo.load_card(n)
        ho = c.get("heldout", {}) or {}
        ret = ho.get("metrics", {}).get("return")
        print(f"zoo:{n:<22}{c.get('preset', '?'):<16}{c.get('sensors', 'device'):<9}"
              f"{c.get('config', '?'):<22}{c.get('training', {}).get('total_timesteps', '?'):>9}"
              f"{ret if ret is None else f'{ret:.4g}':>17}")
    print(f"{len(names)} models in {zoo.zoo_root()}; full card: hapticgym zoo NAME")
    return 0
