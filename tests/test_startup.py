"""Start-up: commands import the heavy libraries only where they need them."""

import subprocess
import sys

import pytest

from tests.conftest import PAPER, ROOT

# (lark imports interegular when it is installed, as with the test extras; it is not a dependency.)
HEAVY = ("networkx", "numpy", "matplotlib", "scipy", "numba", "importlib.metadata", "tqdm")

PROBE = """
import sys
from semiotics.cli import main
status = main(sys.argv[1:])
heavy = {heavy!r}
print(status, sorted(m for m in heavy if m in sys.modules))
"""


def _loaded(argv):
    proc = subprocess.run([sys.executable, "-c", PROBE.format(heavy=HEAVY), *argv], capture_output=True,
                          text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    status, loaded = proc.stdout.strip().splitlines()[-1].split(" ", 1)
    return int(status), loaded


def test_check_of_a_file_without_experiments_imports_none_of_them(tmp_path):
    one = tmp_path / "one.sign"
    one.write_text("is_a(food, object).\n")
    assert _loaded(["check", str(one)]) == (0, "[]")


@pytest.mark.parametrize("argv", [["signs", str(PAPER)], ["query", str(PAPER)], ["format", str(PAPER)]])
def test_commands_over_the_model_and_the_logic_need_no_numerics(argv):
    assert _loaded(argv) == (0, "[]")


def test_the_version_is_read_when_asked_for(capsys):
    from semiotics import __version__
    from semiotics.cli import main
    from semiotics.version import package_version

    with pytest.raises(SystemExit) as info:
        main(["--version"])
    assert info.value.code == 0
    assert capsys.readouterr().out == f"semiotics {package_version()}\n" == f"semiotics {__version__}\n"
