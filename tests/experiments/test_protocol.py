from __future__ import annotations

from collections import Counter

from adroc.experiments.protocol import limits_protocol, pool_divers, pool_protocol


def test_pool_protocol_is_the_papers_162_trials():
    specs = pool_protocol()
    assert len(specs) == 162
    assert Counter(s.pool for s in specs) == {"clear": 108, "cloudy": 54}
    assert Counter(s.distance_m for s in specs) == {3.0: 54, 6.0: 54, 9.0: 54}
    assert Counter(s.angle_deg for s in specs) == {0.0: 54, 45.0: 54, 90.0: 54}
    assert len({s.key for s in specs}) == 162


def test_nine_divers_span_33_to_48_cm_six_clear_three_cloudy():
    divers = pool_divers()
    widths = [d.shoulder_width_m for d in divers]
    assert len(divers) == 9 and min(widths) == 0.33 and max(widths) == 0.48
    assert Counter(d.pool for d in divers) == {"clear": 6, "cloudy": 3}
    cloudy = sorted(d.shoulder_width_m for d in divers if d.pool == "cloudy")
    assert cloudy[0] < 0.37 and cloudy[-1] > 0.44  # narrow to wide in both pools


def test_seeds_depend_only_on_the_experiment_seed_and_the_trial():
    a, b = pool_protocol(), pool_protocol()
    assert [s.seed(7) for s in a] == [s.seed(7) for s in reversed(b)][::-1]
    assert a[0].seed(7) != a[0].seed(8)
    assert len({s.seed(7) for s in a}) == 162


def test_repeats_multiply_the_trials_and_limits_cover_all_three_parts():
    assert len(pool_protocol(repeats=4)) == 324
    parts = Counter(s.experiment for s in limits_protocol(repeats=1))
    assert set(parts) == {"scuba", "scuba_baseline", "push", "long_range"}
    assert parts["scuba"] == parts["scuba_baseline"] == 9
    pushes = {s.push_deg for s in limits_protocol() if s.experiment == "push"}
    assert pushes == {20.0, 30.0, 40.0}
    assert {s.distance_m for s in limits_protocol() if s.experiment == "long_range"} == {12.0, 15.0}
