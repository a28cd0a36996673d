"""Every console script's --help exits 0 and says each default and repeat mark once."""

import re
import subprocess
import sys
from pathlib import Path

import pytest
import tomllib

SCRIPTS = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())["project"][
    "scripts"]


@pytest.mark.parametrize("name", sorted(SCRIPTS))
def test_help_says_each_default_once(name):
    module, function = SCRIPTS[name].split(":")
    done = subprocess.run([sys.executable, "-c", f"import sys; from {module} import {function} "
                           f"as main; sys.exit(main(['--help']))"], capture_output=True, text=True)
    text = " ".join(done.stdout.split())
    assert done.returncode == 0 and done.stdout, done.stderr
    assert not re.search(r"\(default: [^)]*\) \(default: ", text), name
    assert "(repeatable) (repeatable)" not in text, name
    if name not in SUBCOMMANDS:  # theirs list the subcommands, each of which has the option
        assert "--debug" in text, name


SUBCOMMANDS = {"ostrich-import", "ostrich-export", "ostrich-mocap", "ostrich-study"}
