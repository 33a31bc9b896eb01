"""adroc tune: the tuner on a toy objective, resuming, seed overlap, the written preset."""

from __future__ import annotations

import pytest

from adroc.cli import main
from adroc.config import load_config, load_preset
from adroc.errors import ConfigError, InputError
from adroc.experiments import tuning
from adroc.experiments.protocol import pool_protocol

pytest.importorskip("optuna")

PAPER = load_preset("paper")
SPACE = (tuning.Dimension("controller.yaw.kp", 0.1, 3.0),
         tuning.Dimension("controller.surge.kp", 0.1, 3.0))
OPTIMUM = {"controller.yaw.kp": 1.2, "controller.surge.kp": 0.7}


class Quadratic:
    """A known optimum over two configuration keys; counts its calls."""

    def __init__(self) -> None:
        self.calls = 0

    def __call__(self, config):
        self.calls += 1
        value = -((config.controller.yaw.kp - 1.2) ** 2 + (config.controller.surge.kp - 0.7) ** 2)
        return value, {"success_rate": 1.0 + value, "mean_time_s": 10.0}


def _tune(tmp_path, objective, n, **kw):
    storage = None if tmp_path is None else f"sqlite:///{tmp_path / 'study.db'}"
    return tuning.tune(PAPER, kw.pop("space", SPACE), objective,
                       storage=storage, study_name="toy",
                       n_trials=n, progress=False, **kw)


def test_the_tuner_finds_a_known_optimum_of_a_toy_objective():
    result = _tune(None, Quadratic(), 60, sampler_seed=1)  # a study in memory
    for key, best in OPTIMUM.items():
        assert result.params[key] == pytest.approx(best, abs=0.2)
    assert result.value > -0.03 and result.n_complete == 60


@pytest.mark.slow
def test_a_resumed_study_continues_to_the_asked_number_of_candidates(tmp_path):
    first = Quadratic()
    a = _tune(tmp_path, first, 8)
    second = Quadratic()
    b = _tune(tmp_path, second, 12)
    assert (first.calls, second.calls, b.n_complete) == (8, 4, 12)
    assert b.value >= a.value
    third = Quadratic()
    _tune(tmp_path, third, 12)
    assert third.calls == 0  # already complete


def test_a_resume_with_other_arguments_is_refused(tmp_path):
    _tune(tmp_path, Quadratic(), 2)
    with pytest.raises(InputError, match="made with other arguments.*space"):
        _tune(tmp_path, Quadratic(), 3, space=SPACE[:1])
    with pytest.raises(InputError, match="sampler_seed"):
        _tune(tmp_path, Quadratic(), 3, sampler_seed=5)


def test_training_seeds_overlapping_the_evaluation_are_refused():
    specs = tuning.training_specs(2)
    with pytest.raises(InputError, match="--train-seed 0: 162 training trials share a seed"):
        tuning.check_disjoint(specs, 0)
    tuning.check_disjoint(specs, 1)  # disjoint
    evaluation = {s.seed(0) for s in pool_protocol(10)}
    assert not evaluation & {s.seed(1) for s in specs}


def test_the_score_ranks_success_first_and_time_second():
    rows = [{"success": "1", "time_s": "10"}, {"success": "0", "time_s": "120"}]
    slower = [{"success": "1", "time_s": "50"}, {"success": "0", "time_s": "120"}]
    better = [{"success": "1", "time_s": "119"}, {"success": "1", "time_s": "119"}]
    assert tuning.score(better)[0] > tuning.score(rows)[0] > tuning.score(slower)[0]
    assert tuning.score(rows)[1:] == (0.5, 10.0)


def test_the_written_preset_loads_and_carries_the_tuned_keys(tmp_path):
    params = {"controller.yaw.kp": 1.25, "state_machine.search.yaw": 0.35}
    path = tmp_path / "tuned.toml"
    tuning.write_preset(path, tuning.preset_text("paper", params, name="tuned",
                                                 header=["study x, best 1.0"]))
    config = load_config(path)
    assert config.controller.yaw.kp == 1.25 and config.state_machine.search.yaw == 0.35
    assert config.controller.surge == PAPER.controller.surge and config.name == "tuned"
    assert path.read_text().startswith("# study x, best 1.0\npreset = \"paper\"")


def test_a_space_file_adds_keys_and_bad_ones_are_named(tmp_path):
    f = tmp_path / "space.toml"
    f.write_text('[space."controller.yaw.ki"]\nlow = 0.0\nhigh = 0.5\n')
    space = tuning.load_space(f, PAPER)
    assert space[-1] == tuning.Dimension("controller.yaw.ki", 0.0, 0.5)
    assert len(space) == len(tuning.DEFAULT_SPACE) + 1
    f.write_text('[space."controller.nope"]\nlow = 0.0\nhigh = 0.5\n')
    with pytest.raises(ConfigError, match="'controller.nope' is not a configuration key"):
        tuning.load_space(f, PAPER)
    f.write_text('[space."drp.target_point"]\nlow = 0.0\nhigh = 0.5\n')
    with pytest.raises(ConfigError, match="is not a number"):
        tuning.load_space(f, PAPER)
    with pytest.raises(ConfigError, match="low > 0"):
        tuning.Dimension("controller.yaw.kp", 0.0, 1.0, log=True)


def test_an_invalid_candidate_scores_below_every_real_one(tmp_path):
    space = (tuning.Dimension("controller.yaw.kp", -2.0, -1.0),)  # PIDConfig refuses kp < 0
    result = _tune(tmp_path, Quadratic(), 2, space=space)
    assert result.value == tuning.FAILED_SCORE and "kp" in result.attrs["error"]


def test_the_cli_refuses_bad_input(tmp_path, capsys):
    assert main(["tune", "--out", str(tmp_path / "t.txt")]) == 1
    assert "--out must be a .toml file" in capsys.readouterr().err
    assert main(["tune", "--out", str(tmp_path / "t.toml"), "--train-seed", "0"]) == 1
    assert "share a seed with the evaluation set" in capsys.readouterr().err
    assert main(["tune", "--out", str(tmp_path / "t.toml"), "--vehicle", "nope"]) == 1
    assert "nope" in capsys.readouterr().err


@pytest.mark.slow
def test_the_cli_tunes_on_the_simulator_and_writes_a_loadable_preset(tmp_path, capsys):
    out = tmp_path / "t.toml"
    assert main(["tune", "--out", str(out), "--trials", "2", "--repeats", "1", "--quiet",
                 "--workers", "2"]) == 0
    config = load_config(out)
    assert config.name == "t"
    assert "2 complete candidates" in out.read_text()
    assert "wrote" in capsys.readouterr().out


def test_a_candidates_trials_run_alike_on_local_workers_and_on_dask():
    from fake_trials import fake_trial

    from adroc.experiments.runner import connect, map_trials

    distributed = pytest.importorskip("distributed")
    todo = [(s, s.seed(1)) for s in pool_protocol(1)[:6]]
    local = map_trials(fake_trial, todo, workers=1)
    assert [r["key"] for r in local] == [s.key for s, _ in todo]  # the order of todo
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False,
                                  dashboard_address=":0") as cluster:
        client = connect(cluster.scheduler_address)
        try:
            assert map_trials(fake_trial, todo, client=client) == local
            assert map_trials(fake_trial, todo, client=client) == local  # the client serves on
        finally:
            client.close()


def test_the_bundled_tuned_bluerov2_preset_loads_by_name_and_starts_from_paper():
    from adroc.config import config_to_dict, preset_names

    assert "bluerov2-tuned" in preset_names()
    tuned = load_preset("bluerov2-tuned")
    assert tuned.name == "bluerov2-tuned"
    assert tuned.controller.yaw.kp != PAPER.controller.yaw.kp
    # Every key outside the searched space is paper's.
    a, b = config_to_dict(tuned), config_to_dict(PAPER)
    assert a["pilot"] == b["pilot"] and a["watchdog"] == b["watchdog"]
    assert a["drp"] | {"box_target_ratio": 0} == b["drp"] | {"box_target_ratio": 0}
