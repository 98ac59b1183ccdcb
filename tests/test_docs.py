"""The documentation site builds without a warning, covers every environment id, and says
what it shows: the README stays a short front page and its example runs."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import yaml
from hapticgym.envs.registration import CAM_ENVS, ENVS

ROOT = Path(__file__).parents[1]
README_LIMIT = 12 * 1024  # bytes: the README is the front page, the rest lives in docs/


def _nav_files(nav) -> list[str]:
    out: list[str] = []
    for item in nav:
        if isinstance(item, str):
            out.append(item)
        elif isinstance(item, dict):
            for value in item.values():
                out.extend(_nav_files(value) if isinstance(value, list) else [value])
    return out


def _mkdocs_config() -> dict:
    # mkdocs.yml has no custom YAML tags, so safe_load reads it
    return yaml.safe_load((ROOT / "mkdocs.yml").read_text())


def test_mkdocs_build_strict(tmp_path):
    """`mkdocs build --strict`: any warning (a broken link or anchor, a page missing from the
    nav, a docstring mkdocstrings cannot collect) fails the build."""
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f",
         str(ROOT / "mkdocs.yml"), "-d", str(tmp_path / "site")],
        cwd=ROOT, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "site" / "index.html").is_file()
    page = (tmp_path / "site" / "environments" / "hybrid-wall" / "index.html").read_text()
    assert "Action Space" in page and "Observation Space" in page  # the docstring manual


def test_every_env_id_has_a_page_in_the_nav():
    files = _nav_files(_mkdocs_config()["nav"])
    for env_id in {**ENVS, **CAM_ENVS}:
        name = env_id.split("/", 1)[1]
        pages = [f for f in files if f.startswith("environments/")
                 and f"hapticgym/{name}" in (ROOT / "docs" / f).read_text()]
        assert pages, f"no page under docs/environments/ in the nav for {env_id}"


def test_readme_is_short_and_has_no_history():
    text = (ROOT / "README.md").read_text()
    assert len(text.encode()) <= README_LIMIT
    assert not re.search(r"(?:^|[\s(])v[0-9]\b|\(previous\)|\(now\)|results/\w+_v\d", text)


def test_citations_use_keys_not_file_names():
    """Docs, README and configs cite papers by key (docs/references.md), never by a source
    file number or a document outside the repository."""
    files = [ROOT / "README.md", *(ROOT / "docs").rglob("*.md"),
             *(ROOT / "configs").rglob("*.yaml")]
    bad = re.compile(r"[Ss]eeds? 00[0-3]|DESIGN §|DESIGN\.md|seeds/README")
    for path in files:
        for n, line in enumerate(path.read_text().splitlines(), 1):
            assert not bad.search(line), f"{path.relative_to(ROOT)}:{n}: {line.strip()}"


def test_getting_started_example_runs():
    """The first example of the Getting started page (also the README's) runs as printed."""
    page = (ROOT / "docs" / "getting-started.md").read_text()
    code = re.findall(r"```python\n(.*?)```", page, re.S)[0]
    assert code in (ROOT / "README.md").read_text()
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                          text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "rendering" in proc.stdout
