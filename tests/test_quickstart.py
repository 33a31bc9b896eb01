"""The README's Quick start is what CI runs, its main job works, and its Python blocks run."""

from __future__ import annotations

import contextlib
import io
import re
import shlex
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
CI = (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def _commands(block: str) -> list[str]:
    lines = (ln.strip() for ln in block.splitlines())
    return [ln for ln in lines if ln and not ln.startswith("#")]


def _quick_start() -> list[str]:
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    block = re.search(r"```bash\n(.*?)```", section, re.S)
    assert block, "the Quick start has a bash block"
    return _commands(block.group(1))


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README, re.S)


def test_the_quick_start_names_the_venv_and_the_debian_packages_it_needs():
    lines = _quick_start()
    assert lines[0] == "python3 -m venv .venv && . .venv/bin/activate"
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    assert "apt-get install python3-venv libgl1 libglib2.0-0" in section
    assert "python3-venv libgl1 libglib2.0-0" in CI


def test_ci_runs_the_quick_start_lines_as_written_in_order_and_the_tests_last():
    ci_lines = _commands(CI)
    positions = []
    for line in _quick_start():
        assert line in ci_lines, f".ci/run does not run the Quick start's {line!r}"
        positions.append(ci_lines.index(line))
    assert positions == sorted(positions)
    assert ci_lines[-1] == _quick_start()[-1] == "pip install -e '.[all,test]' && python -m pytest"


@pytest.mark.slow
def test_the_quick_starts_main_job_runs_and_reproduces_the_published_trials(tmp_path,
                                                                            monkeypatch):
    pytest.importorskip("matplotlib")  # the figures
    from adroc.cli import main

    job = next(ln for ln in _quick_start() if "adroc experiment" in ln)
    argv = shlex.split(job.split("&&", 1)[1])  # what runs after the install
    assert argv[0] == "adroc"
    monkeypatch.chdir(tmp_path)
    assert main(argv[1:] + ["--quiet"]) == 0
    out = tmp_path / argv[argv.index("--out") + 1]
    for name in ("trials.csv", "summary.json", "table.md", "success.png", "times.png",
                 "run.json", "trials.partial.csv"):
        assert (out / name).stat().st_size > 0, name
    published = ROOT / "docs" / "results" / "pool-paper" / "trials.csv"
    assert (out / "trials.csv").read_bytes() == published.read_bytes()


@pytest.mark.parametrize("index", range(len(_python_blocks())))
def test_each_python_block_of_the_readme_runs_as_written(index, tmp_path, monkeypatch):
    block = _python_blocks()[index]
    if "gymnasium" in block:
        pytest.importorskip("gymnasium")
    monkeypatch.chdir(tmp_path)
    stdout = io.StringIO()
    namespace: dict[str, object] = {"__name__": "readme"}
    with contextlib.redirect_stdout(stdout):
        exec(compile(block, f"README.md python block {index}", "exec"), namespace)
    printed = stdout.getvalue().splitlines()
    for line in block.splitlines():
        shown = re.match(r"\s*print\(.*\)\s+#\s*(.+)$", line)
        if shown:  # a print whose comment shows its output: the output must be that
            assert shown.group(1).strip() in printed, (line, printed)
    result = namespace.get("result")
    if result is not None:  # the simulator snippet: a run that really succeeds, logged
        assert result.success is True
        assert (tmp_path / "run_log.csv").stat().st_size > 0
