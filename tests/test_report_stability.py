"""The report at the precision the computation supports, byte-stable figures, and reruns that
rewrite nothing when their inputs are unchanged."""

from __future__ import annotations

import copy
import io
import json
import math

import pytest
from PIL import Image

import agents.report as report
from agents.benchmark import Job, load_results, run_job
from agents.io import write_if_changed

FIGURE_FUNCTIONS = (
    "figure_seed",
    "figure_orders",
    "figure_agents",
    "figure_responses",
    "figure_arm",
    "figure_summary",
    "figure_learning_curves",
    "figure_gains",
    "figure_learning_curves_all",
)


def _stats(mean, ci95=0.0, median=None, n=2):
    return {"mean": mean, "ci95": ci95, "median": mean if median is None else median, "n": n}


def test_values_below_the_resolution_read_as_such():
    assert report.format_value(1.1e-16, "endpoint_error", 1e3) == "< 10 nm"
    assert report.format_value(3.4e-9, "max_path_deviation", 1e3) == "< 10 nm"
    assert report.format_value(6.3e-16, "terminal_speed", 1e3) == "< 0.1 µm/s"
    assert report.format_value(2e-9, "sparc", fmt="{:.3f}") == "< 1e-6"
    assert report.format_value(0.0, "endpoint_error", 1e3) == "0"  # exact zero stays zero
    assert report.format_value(2.57e-6, "endpoint_error", 1e3) == "0.00257"
    assert report.format_value(-1e-5, "return", fmt="{:.3f}") == "0.000"  # no "-0.000"
    assert report.format_value(None, "ldlj") == "-"
    assert report.format_value(4e-13, "jerk_cost") == "4e-13"  # no resolution: as it is


def test_intervals_of_float_noise_are_left_out_of_the_cells():
    assert report._cell(_stats(1.0015, 5e-17), "jerk_ratio", 1.0, "{:.3f}") == "1.002"
    assert report._cell(_stats(1.2e-16, 2e-17), "endpoint_error", 1e3, "{:.3g}") == "< 10 nm"
    assert report._cell(_stats(0.05, 1e-13), "terminal_speed", 1e3, "{:.3g}") == "50"
    assert report._cell(_stats(4e-4, 2.8e-5), "endpoint_error", 1e3, "{:.3g}") == "0.4 ± 0.028"


def test_summary_cells_and_json_values_are_resolved():
    summary = {
        "jerk_ratio": _stats(1.0015384615, 5e-17),
        "endpoint_error": _stats(1.2e-16, 2e-17),
        "success": _stats(1.0),
    }
    results = [{"env": "MinJerk/PointReach1D-v0", "agent": "min_jerk", "seed": 0,
                "episodes": [{}, {}], "summary": summary}]  # fmt: skip
    assert "| PointReach1D-v0 | 1.002 / < 10 nm / 100% |" in report.summary_table(results)
    resolved = report.resolved_summary(summary)
    assert resolved["jerk_ratio"] == _stats(1.002, 0.0, 1.002)
    assert resolved["endpoint_error"] == _stats(0.0, 0.0, 0.0)
    texts = report._table_texts(results)
    data = json.loads(texts["json"])
    assert data["precision"]["significant_digits"] == report.SIGNIFICANT_DIGITS
    assert data["results"][0]["summary"]["endpoint_error"]["mean"] == 0.0
    assert "1.002,0.0,1.002,2" in texts["csv"]
    assert math.isnan(report.resolved(None, "ldlj"))
    assert report.resolved(0.000242546, "terminal_speed") == 0.0002425


def test_update_readme_replaces_only_the_results_block(tmp_path):
    readme = tmp_path / "README.md"
    readme.write_text("top\n<!-- results:start -->\nold\n<!-- results:end -->\nbottom\n")
    assert report.update_readme(readme, ["| a |", "new"])
    assert readme.read_text() == (
        "top\n<!-- results:start -->\n| a |\nnew\n<!-- results:end -->\nbottom\n"
    )
    assert not report.update_readme(readme, ["| a |", "new"])  # same content: not rewritten
    plain = tmp_path / "PLAIN.md"
    plain.write_text("no markers\n")
    assert not report.update_readme(plain, ["x"])
    assert plain.read_text() == "no markers\n"
    assert not report.update_readme(tmp_path / "missing.md", ["x"])


def test_write_if_changed_leaves_an_equal_file_alone(tmp_path):
    path = tmp_path / "a.txt"
    assert write_if_changed(path, "same ±\n")
    before = path.stat().st_mtime_ns
    assert not write_if_changed(path, "same ±\n")
    assert not write_if_changed(path, "same ±\n".encode())
    assert path.stat().st_mtime_ns == before
    assert write_if_changed(path, "other\n")
    assert path.read_text() == "other\n"


def test_two_saves_of_a_figure_are_byte_identical_without_a_software_version(tmp_path):
    first = report.figure_seed(tmp_path / "a.png").read_bytes()
    second = report.figure_seed(tmp_path / "b.png").read_bytes()
    assert first == second
    assert "Software" not in Image.open(io.BytesIO(first)).info


def test_drawn_trajectories_round_away_noise():
    import numpy as np

    tr = {"t": np.array([[0.0, 0.01]]), "pos": np.array([[[0.1 + 1e-13], [-1e-12]]])}
    drawn = report.drawn_trajectories(tr, slice(0, 1))
    assert drawn["pos"][0, 0, 0] == 0.1
    assert str(drawn["pos"][0, 1, 0]) == "0.0"  # no negative zero
    noisy = {**tr, "pos": tr["pos"] + 2e-14}
    assert report._digest(drawn) == report._digest(report.drawn_trajectories(noisy, slice(0, 1)))


@pytest.fixture
def small_benchmark(tmp_path, monkeypatch):
    """Two jobs' results in ``tmp_path/results``, a README beside it, an empty policy folder.

    The source files the figures' digests read are the ones of the first report, so that a
    file saved in the checkout while the test runs is not a changed input.
    """
    frozen: dict[tuple[str, ...], dict[str, bytes]] = {}
    source_files = report._source_files

    def first_source_files(*packages):
        if packages not in frozen:
            frozen[packages] = {k: p.read_bytes() for k, p in source_files(*packages).items()}
        return frozen[packages]

    monkeypatch.setattr(report, "_source_files", first_source_files)
    out = tmp_path / "results"
    jobs = [Job("MinJerk/PointReach2D-v0", agent, 0, 2) for agent in ("feedback", "min_jerk")]
    for job in jobs:
        run_job(job, out)
    (tmp_path / "models").mkdir()
    (tmp_path / "README.md").write_text("<!-- results:start -->\n<!-- results:end -->\n")
    return out, jobs, load_results(jobs, out), tmp_path / "models"


def _snapshot(folder):
    return {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in folder.rglob("*") if p.is_file()}


def test_a_rerun_with_unchanged_inputs_draws_and_rewrites_nothing(small_benchmark, monkeypatch):
    out, jobs, results, models = small_benchmark
    written = report.build_report(results, jobs, out, model_root=models)
    for name in ("benchmark.md", "summary.md", "benchmark.csv", "benchmark.json"):
        assert out / name in written
    assert out.parent / "README.md" in written
    assert "< 10 nm" in (out.parent / "README.md").read_text()
    for name in ("seed_min_jerk", "speed_profiles_by_order", "agents_PointReach2D-v0", "summary"):
        assert out / "figures" / f"{name}.png" in written
    record = json.loads((out / "figures" / report.MANIFEST_NAME).read_text())
    assert record["learned_gains.png"]["png"] is None  # nothing to draw, and that is recorded
    before = _snapshot(out.parent)

    def must_not_run(*args, **kwargs):
        raise AssertionError("a figure was drawn again")

    for name in (*FIGURE_FUNCTIONS, "_pyplot", "cost_order_profiles", "gain_schedules"):
        monkeypatch.setattr(report, name, must_not_run)
    assert report.build_report(results, jobs, out, model_root=models) == []
    assert _snapshot(out.parent) == before  # bytes and modification times


def test_figures_drawn_again_from_the_same_inputs_have_the_same_bytes(small_benchmark):
    out, jobs, results, models = small_benchmark
    report.build_report(results, jobs, out, model_root=models)
    record = out / "figures" / report.MANIFEST_NAME
    before = _snapshot(out.parent)
    record.unlink()  # a fresh checkout has no record: every figure is drawn
    assert report.build_report(results, jobs, out, model_root=models) == [record]
    after = _snapshot(out.parent)
    assert after.pop(record)[1] == before.pop(record)[1]  # the same record, written anew
    assert after == before  # every other file: same bytes, same modification time


def test_a_changed_input_redraws_only_its_figure(small_benchmark, monkeypatch):
    out, jobs, results, models = small_benchmark
    report.build_report(results, jobs, out, model_root=models)
    seed = (out / "figures" / "seed_min_jerk.png").stat().st_mtime_ns
    drawn = []
    original = report.figure_summary

    def counted(*args, **kwargs):
        drawn.append("summary")
        return original(*args, **kwargs)

    def must_not_run(*args, **kwargs):
        raise AssertionError("a figure whose inputs did not change was drawn")

    for name in FIGURE_FUNCTIONS:
        monkeypatch.setattr(report, name, must_not_run)
    monkeypatch.setattr(report, "figure_summary", counted)
    changed = copy.deepcopy(results)
    changed[1]["summary"]["jerk_ratio"]["mean"] *= 3
    written = report.build_report(changed, jobs, out, model_root=models)
    assert drawn == ["summary"]
    assert out / "figures" / "summary.png" in written
    assert (out / "figures" / "seed_min_jerk.png").stat().st_mtime_ns == seed
    # a figure file that no longer matches the record is drawn again
    (out / "figures" / "summary.png").write_bytes(b"edited")
    report.build_report(changed, jobs, out, model_root=models)
    assert drawn == ["summary", "summary"]
    assert (out / "figures" / "summary.png").read_bytes().startswith(b"\x89PNG")


def test_the_learning_curves_of_every_algorithm_follow_ppos_stages(tmp_path):
    models = tmp_path / "models"
    for name, start in (
        ("PointReach1D-v0-stage1", None),
        ("PointReach1D-v0", "PointReach1D-v0-stage1"),
    ):
        (models / name).mkdir(parents=True)
        hyperparams = {"init_from": f"models/{start}"} if start else {}
        (models / name / "config.yml").write_text(json.dumps({"hyperparams": hyperparams}))
        (models / name / "curve.csv").write_text("steps,return\n0,-999\n100,-1\n")
    (models / "sac" / "PointReach1D-v0").mkdir(parents=True)
    (models / "sac" / "PointReach1D-v0" / "curve.csv").write_text(
        "steps,episodes,return_median,return_mean,wall_time\n50,1,-5,-6,1\n"
    )
    results = [
        {
            "agent": "optimal",
            "env": "MinJerk/PointReach1D-v0",
            "summary": {"return": _stats(-0.001)},
        }
    ]
    curves = report.all_learning_curves(models, results)
    assert list(curves) == ["PointReach1D-v0"]
    ppo = curves["PointReach1D-v0"]["ppo"]
    assert ppo["stages"] == ["PointReach1D-v0-stage1", "PointReach1D-v0"]
    assert ppo["steps"].tolist() == [0, 100, 100, 200] and ppo["starts"].tolist() == [100]
    assert curves["PointReach1D-v0"]["sac"]["return"].tolist() == [-5.0]
    assert curves["PointReach1D-v0"]["baseline"] == {"agent": "optimal", "return": -0.001}
    path = report.figure_learning_curves_all(curves, tmp_path / "all.png")
    assert path.read_bytes().startswith(b"\x89PNG")
    assert report.figure_learning_curves_all({}, tmp_path / "none.png") is None
