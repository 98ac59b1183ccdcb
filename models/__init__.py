"""The model zoo: trained partitioners shipped with the package, one folder each (``card.yaml``,
the run's ``config.yaml`` and ``run.json``, ``best_model.zip``); see :mod:`hapticgym.agents.zoo`."""
