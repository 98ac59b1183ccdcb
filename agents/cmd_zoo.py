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
    rows = [("name", "preset", "sensors", "config", "steps", "held-out return")]
    for n in names:
        c = zoo.load_card(n)
        ret = (c.get("heldout", {}) or {}).get("metrics", {}).get("return")
        rows.append((f"zoo:{n}", str(c.get("preset", "?")), str(c.get("sensors", "device")),
                     str(c.get("config", "?")),
                     str(c.get("training", {}).get("total_timesteps", "?")),
                     "?" if ret is None else f"{ret:.4g}"))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  ".join(v.ljust(w) if i < 4 else v.rjust(w)
                        for i, (v, w) in enumerate(zip(r, widths))))
    print(f"{len(names)} models in {zoo.zoo_root()}; full card: hapticgym zoo NAME")
    return 0
