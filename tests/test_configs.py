"""The shipped configs: every file under configs/ is a valid config (a sweep, a study or one case),
and every config a Makefile target runs is shipped."""

import re
from pathlib import Path

import pytest

from wallimpact import config as C
from wallimpact import study, sweep

ROOT = Path(__file__).parent.parent
CONFIGS = sorted((ROOT / "configs").glob("*.yaml"))


@pytest.mark.parametrize("path", CONFIGS, ids=[p.name for p in CONFIGS])
def test_shipped_config_expands(path):
    tree = C.load_yaml(path)
    if "study" in tree:
        name, cases, rows = study.expand_study(tree)
        assert rows and len(cases) <= len(rows)
    elif "sweep" in tree:
        name, cases = sweep.expand(tree)
        assert len({c.id for c in cases}) == len(cases)  # no two cases of one id
    else:
        C.resolve(tree)  # one case: it validates
        return
    assert cases
    # the output folder is the config's name; a file named after another config would write into its folder
    assert name == path.stem, f"{path.name}: name {name!r} differs from the file's stem"


def test_every_config_the_makefile_runs_is_shipped():
    text = (ROOT / "Makefile").read_text()
    named = set(re.findall(r"configs/([\w.]+\.yaml)", text))  # not make vof-cfl-spread's cfl$$c
    assert named, "the Makefile names no config"
    missing = sorted(n for n in named if not (ROOT / "configs" / n).is_file())
    assert not missing, f"the Makefile runs configs that do not exist: {missing}"
