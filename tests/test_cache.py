"""numba's compiled kernels go to a per-user cache folder, never into the package (semiotics.cache)."""

from __future__ import annotations

import os
import subprocess
import sys

from tests.conftest import ROOT

PRINT = "import os, semiotics; print(os.environ['NUMBA_CACHE_DIR'])"


def _python(code: str, env: dict[str, str], cwd=ROOT) -> str:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=cwd, env=env,
                          timeout=600)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip()


def _env(**values: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", "XDG_CACHE_HOME")}
    env.update(values)
    return env


def test_the_user_cache_folder_is_used_unless_the_user_names_one(tmp_path):
    folder = _python(PRINT, _env(XDG_CACHE_HOME=str(tmp_path / "xdg")))
    if sys.platform.startswith("linux"):
        assert os.path.dirname(folder) == str(tmp_path / "xdg" / "semiotics" / "numba")
    assert not folder.startswith(str(ROOT))
    mine = str(tmp_path / "mine")
    assert _python(PRINT, _env(NUMBA_CACHE_DIR=mine, XDG_CACHE_HOME=str(tmp_path / "xdg"))) == mine


def test_numba_imported_first_still_caches_there(tmp_path):
    code = "import numba, semiotics; print(numba.config.CACHE_DIR)"
    folder = _python(code, _env(XDG_CACHE_HOME=str(tmp_path)))
    assert os.path.basename(os.path.dirname(folder)) == "numba" and not folder.startswith(str(ROOT))
    if sys.platform.startswith("linux"):
        assert os.path.dirname(folder) == str(tmp_path / "semiotics" / "numba")


def test_changed_sources_compile_into_a_fresh_folder(tmp_path):
    """numba checks a cached function only against its own file: a changed stage gets a new folder."""
    from semiotics.cache import sources_stamp

    (tmp_path / "worlds").mkdir()
    kernel = tmp_path / "worlds" / "kernels.py"
    kernel.write_text("x = 1\n")
    before = sources_stamp([str(tmp_path)])
    assert sources_stamp([str(tmp_path)]) == before
    kernel.write_text("x = 22\n")
    assert sources_stamp([str(tmp_path)]) != before


def test_a_run_writes_its_kernels_to_the_cache_folder_only(tmp_path):
    """A compiled kernel's index file lands in the cache folder, none beside the sources (one small
    kernel of the engine: where numba writes is set once, at import, for every kernel)."""
    cache = tmp_path / "cache"
    before = {p for p in ROOT.rglob("*.nbi")}
    code = ("import numpy as np; from semiotics.learning.engine import note; "
            "slots = np.full((8, 2), -1, dtype=np.int64); slots[:, 1] = 0; "
            "assert note(slots, 5) == 1 and note(slots, 5) == 0")
    _python(code, _env(XDG_CACHE_HOME=str(cache)))
    found = list((cache / "semiotics" / "numba").rglob("*.nbi"))
    assert found and all("engine" in p.name for p in found)
    assert {p for p in ROOT.rglob("*.nbi")} == before
