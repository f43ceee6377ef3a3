"""The examples run (on a coarse cloth mesh, to take seconds)."""

import importlib.util
import subprocess
import sys
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def run(script, *args, cwd):
    out = subprocess.run(
        [sys.executable, str(EXAMPLES / script), *args], capture_output=True, text=True, cwd=cwd
    )
    assert out.returncode == 0, out.stdout + out.stderr
    return out.stdout


def test_the_plot_example_estimates_plans_and_saves_its_figure(tmp_path):
    text = run("grasp_plot.py", "--edge", "0.04", "--out", str(tmp_path / "g.png"), cwd=tmp_path)
    assert "estimated node:" in text or "estimated mid:" in text, text
    if importlib.util.find_spec("matplotlib") is not None:
        assert (tmp_path / "g.png").stat().st_size > 0
    else:
        assert "matplotlib is not installed" in text


def test_the_policy_example_runs_its_rounds(tmp_path):
    text = run("episode_policy.py", "--edge", "0.04", "--rounds", "2", cwd=tmp_path)
    assert text.startswith("round 1: estimated "), text
    assert "robot time" in text
