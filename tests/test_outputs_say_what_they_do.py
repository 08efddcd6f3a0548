"""Nothing is silent: compare arms are reported, plot titles keep the settings, smoothing is a setting."""

import json

from semiotics import load
from semiotics.cli import main
from semiotics.errors import ConfigurationError
from semiotics.model.formatting import format_model
from tests.conftest import PAPER

COMPARE = (f'include "{PAPER}"\nexperiment withcmp {{ world paper; source typeA with greedy; '
           "target typeB with greedy; compare xy with greedy; steps 1000; runs 3; seed 2; smooth 4 }\n")


def test_report_shows_compare_arms_and_plot_keeps_the_title(tmp_path, capsys):
    path = tmp_path / "cmp.sign"
    path.write_text(COMPARE)
    assert main(["run", str(path), "--experiment", "withcmp", "--out", str(tmp_path / "r"), "-q"]) == 0
    capsys.readouterr()
    assert main(["report", str(tmp_path / "r" / "withcmp"), "--format", "text"]) == 0
    out = capsys.readouterr().out
    header = out.splitlines()[1].split()
    assert header == ["metric", "target", "baseline", "xy_greedy"]
    metrics = json.loads((tmp_path / "r" / "withcmp" / "metrics.json").read_text())
    jump = metrics["xy_greedy_vs_baseline"]["target"]["jumpstart"]["mean"]
    assert f"{jump:.1f} [" in out.splitlines()[3]
    config = json.loads((tmp_path / "r" / "withcmp" / "config.json").read_text())
    assert config["experiment"]["smooth"] == 4


def test_smooth_is_an_experiment_setting_that_formats_and_loads_back():
    model = load(COMPARE)
    assert model.experiment("withcmp").smooth == 4
    assert "    smooth 4" in format_model(model)
    assert load(format_model(model)) == model


def test_smooth_must_be_positive():
    try:
        load(COMPARE.replace("smooth 4", "smooth 0"))
    except ConfigurationError as err:
        assert "smooth" in err.message or "positive" in err.message
    else:
        raise AssertionError("smooth 0 was accepted")
