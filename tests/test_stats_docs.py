"""The results pages' report script runs on small runs (the pages' commands run in tests/test_readme.py)."""

from semiotics.cli import main
from tests.conftest import ROOT


def test_the_results_report_script_runs_on_small_runs(tmp_path):
    import runpy
    import sys

    out, docs = tmp_path / "out", tmp_path / "docs"
    assert main(["run", str(ROOT / "examples" / "paper.sign"), "--experiment", "fig4", "--runs", "3", "--steps", "2000",
                 "--episode", "500", "--replicate", "3", "--out", str(out / "replicated"), "-q"]) == 0
    argv = sys.argv
    sys.argv = ["questions_report.py", str(out), str(docs)]
    try:
        runpy.run_path(str(ROOT / "examples" / "questions_report.py"), run_name="__main__")
    finally:
        sys.argv = argv
    assert (docs / "paper_replicates.png").read_bytes().startswith(b"\x89PNG")
    assert (docs / "questions_source.png").is_file()
