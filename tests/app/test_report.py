"""``phalanx report`` on a synthetic multirun: means and sample standard deviations."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from run_folders import write_run

from phalanx.cli import main
from phalanx.report import (
    _evaluation_env,
    against,
    field_label,
    find_runs,
    group_settings,
    late_values,
    plot_against,
    plot_distributions,
    report,
    results_page,
    section_rows,
    step_band,
    step_curves,
    visit_maps,
)


def _fake_sweep(root: Path, values: dict[tuple[str, int], list[float]]) -> None:
    """One fake run per seed of every ``(algo, view radius) -> coverages`` entry."""
    job = 0
    for (algo, view), coverages in values.items():
        for seed, coverage in enumerate(coverages):
            write_run(root / str(job), algo=algo, seed=seed, view=view, coverage=coverage)
            job += 1


def test_report_means_and_std_over_seeds(tmp_path: Path, capsys) -> None:
    values = {
        ("mapf_dqn", 3): [0.5, 0.7, 0.9],
        ("mapf_dqn", 5): [0.8, 0.8, 0.8],
        ("random", 3): [0.1, 0.3, 0.2],
    }
    _fake_sweep(tmp_path, values)
    result = report(tmp_path)
    rows = {row["setting"]: row for row in result.rows}
    assert set(rows) == {
        "formation / mapf_dqn (env.view_radius=3)",
        "formation / mapf_dqn (env.view_radius=5)",
        "formation / random",
    }
    mean, std = rows["formation / mapf_dqn (env.view_radius=3)"]["coverage"]
    assert math.isclose(mean, 0.7) and math.isclose(std, 0.2)
    mean, std = rows["formation / random"]["coverage"]
    assert math.isclose(mean, 0.2) and math.isclose(std, 0.1)
    assert math.isclose(
        rows["formation / mapf_dqn (env.view_radius=5)"]["coverage"][1], 0.0, abs_tol=1e-12
    )
    assert rows["formation / random"]["seeds"] == 3
    assert "| formation / random | 3 | 100 | 11 ± 1 | 0.200 ± 0.100 |" in result.table
    zero_shot = rows["formation / random"]["x: coverage"]
    assert math.isclose(zero_shot[0], 0.1) and math.isclose(zero_shot[1], 0.05)
    assert "x: coverage" in result.table.splitlines()[0]
    assert (tmp_path / "report.md").read_text().strip() == result.table
    assert (tmp_path / "report.png").stat().st_size > 0
    assert set(result.files) == {"table", "plot", "marl_eval", "marl_eval_final"}  # no curves
    exported = json.loads((tmp_path / "marl_eval.json").read_text())
    random_runs = exported["formation"]["default"]["random"]
    assert sorted(random_runs) == ["run_0", "run_1", "run_2"]
    assert random_runs["run_1"]["absolute_metrics"]["coverage"] == [0.3]
    assert random_runs["run_1"]["step_2"] == {"step_count": 30, "coverage": [0.3 * 3 / 3]}
    assert "env.view_radius=3" in exported["formation"]
    assert main(["report", str(tmp_path)]) == 0
    assert result.table in capsys.readouterr().out


def test_a_key_missing_from_older_runs_does_not_split_a_setting(tmp_path: Path) -> None:
    _fake_sweep(tmp_path, {("mapf_dqn", 3): [0.5, 0.7, 0.9], ("random", 3): [0.2]})
    for job, value in (("1", "2"), ("2", "2"), ("3", "4")):  # run 0 predates env.history_frames
        config = tmp_path / job / "config.yaml"
        config.write_text(config.read_text() + f"  history_frames: {value}\n")
    rows = {row["setting"]: row for row in report(tmp_path).rows}
    assert set(rows) == {"formation / mapf_dqn", "formation / random"}
    assert rows["formation / mapf_dqn"]["seeds"] == 3
    (tmp_path / "2" / "config.yaml").write_text(
        (tmp_path / "2" / "config.yaml")
        .read_text()
        .replace("history_frames: 2", "history_frames: 3")
    )
    # the run without the key ran with its default (configs/env/formation.yaml: 2)
    rows = {row["setting"]: row["seeds"] for row in report(tmp_path).rows}
    assert rows == {
        "formation / mapf_dqn (env.history_frames=2)": 2,
        "formation / mapf_dqn (env.history_frames=3)": 1,
        "formation / random": 1,
    }


def test_a_run_key_missing_from_older_runs_reads_as_its_default(tmp_path: Path) -> None:
    _fake_sweep(tmp_path, {("mapf_dqn", 2): [0.5, 0.7]})
    config = tmp_path / "1" / "config.yaml"  # run 0 predates eval.select (it judged the last)
    config.write_text(config.read_text() + "eval:\n  select: best\n")
    rows = {row["setting"]: row["seeds"] for row in report(tmp_path).rows}
    assert rows == {
        "formation / mapf_dqn (eval.select=best)": 1,
        "formation / mapf_dqn (eval.select=last)": 1,
    }


def test_report_on_one_real_run(formation_run: Path) -> None:
    result = report(formation_run)
    assert len(result.rows) == 1 and result.rows[0]["seeds"] == 1
    assert "formation / mapf_dqn" in result.table


def test_report_without_runs_is_one_sentence(tmp_path: Path, capsys) -> None:
    assert main(["report", str(tmp_path)]) == 2
    assert "no run" in capsys.readouterr().err


def test_step_band_pads_short_curves_with_their_last_value() -> None:
    steps, mean, std = step_band([[0.0, 0.5, 1.0], [0.2, 0.4]])
    assert steps.tolist() == [1, 2, 3]
    assert np.allclose(mean, [0.1, 0.45, 0.7])  # the second curve holds 0.4 on step 3
    assert np.allclose(std, np.array([0.2, 0.1, 0.6]) / np.sqrt(2))  # sample std of two
    assert step_band([[0.3, 0.6]])[2].tolist() == [0.0, 0.0]


def test_report_draws_step_curves_and_visit_maps(tmp_path: Path, capsys) -> None:
    curves = {
        "mapf_dqn": [[0.0, 0.5, 1.0], [0.0, 0.25]],
        "random": [[0.0, 0.1]],
    }
    corner, centre = np.zeros((3, 3)), np.zeros((3, 3))
    corner[0, 0] = centre[1, 1] = 1.0
    for job, (algo, seed) in enumerate([("mapf_dqn", 0), ("mapf_dqn", 1), ("random", 0)]):
        write_run(
            tmp_path / str(job),
            algo=algo,
            seed=seed,
            view=3,
            coverage=0.5,
            curve=curves[algo][seed],
            visits=(corner, centre)[seed] if algo == "mapf_dqn" else None,
        )
    # a random run without curve: its seed is missing from the band, not a zero curve
    write_run(tmp_path / "3", algo="random", seed=1, view=3, coverage=0.5)
    result = report(tmp_path)
    settings = group_settings(find_runs(tmp_path))
    panels = step_curves(settings)
    assert list(panels) == ["tag=x"]
    name, seeds = panels["tag=x"]["formation / mapf_dqn"]
    assert name == "coverage_by_step" and len(seeds) == 2
    steps, mean, std = step_band(seeds)
    assert steps.tolist() == [1, 2, 3] and np.allclose(mean, [0.0, 0.375, 0.625])
    assert np.allclose(std, [0.0, 0.25 / np.sqrt(2), 0.75 / np.sqrt(2)])
    assert panels["tag=x"]["formation / random"][1] == curves["random"]
    assert result.files["steps"] == tmp_path / "report_steps.png"
    assert result.files["steps"].stat().st_size > 0
    maps = visit_maps(settings)
    assert list(maps) == ["formation / mapf_dqn [eval_x]"]
    expected = np.zeros((3, 3))
    expected[0, 0] = expected[1, 1] = 0.5
    assert np.allclose(maps["formation / mapf_dqn [eval_x]"]["team0"], expected)
    assert result.files["heatmaps"].stat().st_size > 0
    assert "by_step" not in result.table
    assert main(["report", str(tmp_path)]) == 0
    assert capsys.readouterr().out.strip() == result.table


def test_report_takes_the_final_curve_and_keeps_lists_out_of_the_table(tmp_path: Path) -> None:
    write_run(tmp_path / "0", algo="random", seed=0, view=3, coverage=0.5)
    summary_path = tmp_path / "0" / "summary.json"
    summary = json.loads(summary_path.read_text())
    summary["eval"]["alive_by_step"] = [1.0, 0.5]
    summary_path.write_text(json.dumps(summary))
    result = report(tmp_path)
    panels = step_curves(group_settings(find_runs(tmp_path)))
    assert panels == {"final evaluation": {"formation / random": ("alive_by_step", [[1.0, 0.5]])}}
    assert "alive_by_step" not in result.table and "steps" in result.files
    exported = json.loads((tmp_path / "marl_eval.json").read_text())
    metrics = exported["formation"]["default"]["random"]["run_0"]["absolute_metrics"]
    assert "alive_by_step" not in metrics and metrics["coverage"] == [0.5]


def test_visit_maps_of_different_sizes_are_one_sentence(tmp_path: Path) -> None:
    for seed, side in enumerate((3, 4)):
        grid = np.full((side, side), 1.0 / side**2)
        write_run(tmp_path / str(seed), algo="random", seed=seed, view=3, coverage=0.5, visits=grid)
    with pytest.raises(ValueError, match="different grid sizes"):
        report(tmp_path)


def test_against_gives_mean_and_std_per_algo_and_value(tmp_path: Path) -> None:
    values = {("mapf_dqn", 2): [0.2, 0.4], ("mapf_dqn", 4): [0.9, 0.7], ("random", 4): [0.3]}
    _fake_sweep(tmp_path, values)
    runs = find_runs(tmp_path)
    lines = against(runs, "env.view_radius", "coverage")
    assert lines["mapf_dqn"][0] == [2, 4]
    np.testing.assert_allclose(lines["mapf_dqn"][1], [0.3, 0.8])
    np.testing.assert_allclose(lines["mapf_dqn"][2], [math.sqrt(0.02)] * 2)
    assert lines["random"][0] == [4] and lines["random"][2][0] == 0.0
    assert against(runs, "env.view_radius", "win_rate") == {}
    assert plot_against(runs, "env.view_radius", ("coverage",), tmp_path / "k.png").is_file()
    with pytest.raises(ValueError, match="no config key 'env.n_teamz'"):
        against(runs, "env.n_teamz", "coverage")


def test_late_values_pool_the_last_half_of_each_run(tmp_path: Path) -> None:
    for seed in range(2):
        write_run(tmp_path / str(seed), algo="mapf_dqn", seed=seed, view=3, coverage=0.5)
    write_run(tmp_path / "2", algo="mapf_dqn", seed=0, view=5, coverage=0.9)
    # _fake_run logs eval/coverage = coverage * i / 3 at iterations 1..3: the last half is i = 2
    # and 3 (int(3 * 0.5) = 1 row skipped).
    groups = late_values(find_runs(tmp_path), "env.view_radius", "eval/coverage")
    np.testing.assert_allclose(groups[3], [1 / 3, 0.5, 1 / 3, 0.5])
    np.testing.assert_allclose(groups[5], [0.6, 0.9])
    path = plot_distributions(groups, "env.view_radius", "eval/coverage", tmp_path / "d.png")
    assert path.stat().st_size > 0


def test_archive_keeps_what_report_reads_and_nothing_else(tmp_path: Path, capsys) -> None:
    sweep = tmp_path / "sweep"
    _fake_sweep(sweep, {("mapf_dqn", 3): [0.5, 0.7, 0.9], ("random", 3): [0.1, 0.3, 0.2]})
    (sweep / "0" / "checkpoint.pt").write_bytes(b"weights and replay memory")
    (sweep / "0" / ".hydra").mkdir()
    (sweep / "0" / ".hydra" / "overrides.yaml").write_text("- seed=0\n")
    dest = tmp_path / "archive"
    assert main(["archive", str(sweep), str(dest)]) == 0
    assert json.loads(capsys.readouterr().out) == {"runs": 6, "dest": str(dest)}
    assert not (dest / "0" / "checkpoint.pt").exists()
    assert (dest / "0" / ".hydra" / "overrides.yaml").read_text() == "- seed=0\n"
    assert sorted(p.name for p in (dest / "1").iterdir()) == [
        "config.yaml", "eval_x.json", "metrics.csv", "summary.json",
    ]  # fmt: skip
    original, copy = report(sweep), report(dest)
    assert copy.rows == original.rows
    assert [run.metrics for run in find_runs(dest)] == [run.metrics for run in find_runs(sweep)]


def test_archive_inside_its_source_is_one_sentence(tmp_path: Path, capsys) -> None:
    _fake_sweep(tmp_path, {("random", 3): [0.1]})
    assert main(["archive", str(tmp_path), str(tmp_path / "kept")]) == 2
    assert "lies inside" in capsys.readouterr().err
    assert main(["archive", str(tmp_path)]) == 2
    assert "needs a run or multirun directory and a destination" in capsys.readouterr().err


MANIFEST = """\
title: Test results
intro: Fake runs of two algorithms.
sections:
  - title: Coverage against the view radius
    folders: sweep
    text: >-
      What the table shows,
      in two lines.
    against: env.view_radius
    tags: [x]
  - title: One setting from a glob
    folders: ["sweep/[0-2]"]
    fields: [coverage]
    tags: []
    settings: [env.view_radius]
"""


def _fake_results(root: Path) -> None:
    """A results folder: one sweep of fake runs that recorded their Hydra overrides (as
    ``phalanx archive`` keeps them) and the manifest :data:`MANIFEST`."""
    values = {
        ("mapf_dqn", 3): [0.5, 0.7, 0.9],
        ("mapf_dqn", 5): [0.8, 0.8, 0.8],
        ("random", 3): [0.1, 0.3, 0.2],
    }
    _fake_sweep(root / "sweep", values)
    job = 0
    for (algo, view), coverages in values.items():
        for seed in range(len(coverages)):
            hydra = root / "sweep" / str(job) / ".hydra"
            hydra.mkdir()
            overrides = ["env=formation", f"algo={algo}", f"env.view_radius={view}", f"seed={seed}"]
            (hydra / "overrides.yaml").write_text("".join(f"- {item}\n" for item in overrides))
            job += 1
    (root / "sections.yaml").write_text(MANIFEST)


def test_markdown_page_of_a_manifest(tmp_path: Path, capsys) -> None:
    _fake_results(tmp_path)
    page = results_page(tmp_path)
    lines = page.splitlines()
    assert lines[0] == "# Test results"
    assert lines[2].startswith("Fake runs of two algorithms. This page is generated")
    assert f"phalanx report {tmp_path.as_posix()}/ --markdown > RESULTS.md" in lines[2]
    assert "## Coverage against the view radius" in lines
    assert "What the table shows, in two lines." in lines
    columns = (
        "algo | `env.view_radius` | n | coverage | return per agent | steps | x | train time (s)"
    )
    assert f"| {columns} |" in lines
    # mean ± sample std over the seeds, n, learners before the random policy
    rows = [line for line in lines if line.startswith(("| mapf_dqn", "| random"))]
    assert rows[:3] == [
        "| mapf_dqn | 3 | 3 | 0.70 ± 0.20 | 1.40 ± 0.40 | 50.00 ± 0.00 | 0.35 ± 0.10 | 11 ± 1 |",
        "| mapf_dqn | 5 | 3 | 0.80 ± 0.00 | 1.60 ± 0.00 | 50.00 ± 0.00 | 0.40 ± 0.00 | 11 ± 1 |",
        "| random | 3 | 3 | 0.20 ± 0.10 | 0.40 ± 0.20 | 50.00 ± 0.00 | 0.10 ± 0.05 | 11 ± 1 |",
    ]
    # the commands, rebuilt from the recorded overrides: one sweep per full grid
    assert "phalanx train -m env=formation algo=mapf_dqn env.view_radius=3,5 seed=0,1,2" in lines
    assert "phalanx train -m env=formation algo=random env.view_radius=3 seed=0,1,2" in lines
    # a section may read a subset of a folder (a glob): one setting, its own command
    second = page.split("## One setting from a glob", 1)[1].splitlines()
    assert "| algo | n | coverage | train time (s) |" in second
    assert "| mapf_dqn | 3 | 0.70 ± 0.20 | 11 ± 1 |" in second
    assert "Settings: `env.view_radius=3`." in second
    assert "phalanx train -m env=formation algo=mapf_dqn env.view_radius=3 seed=0,1,2" in second
    assert not list(tmp_path.glob("report*")) and not (tmp_path / "marl_eval.json").exists()
    assert main(["report", "--markdown", str(tmp_path)]) == 0
    assert capsys.readouterr().out == page


def test_markdown_page_names_the_keys_of_runs_without_overrides(tmp_path: Path) -> None:
    _fake_results(tmp_path)
    for path in (tmp_path / "sweep").glob("[0-2]/.hydra/overrides.yaml"):
        path.unlink()
    second = results_page(tmp_path).split("## One setting from a glob", 1)[1]
    assert "# 3 runs without recorded overrides; they differ in: seed=0,1,2" in second


def test_markdown_page_errors_are_one_sentence(tmp_path: Path, capsys) -> None:
    (tmp_path / "sections.yaml").write_text(MANIFEST)
    assert main(["report", str(tmp_path), "--markdown"]) == 2  # no run at all
    assert "no run (a folder with summary.json) found" in capsys.readouterr().err
    _fake_results(tmp_path / "results")
    manifest = tmp_path / "results" / "sections.yaml"
    manifest.write_text(MANIFEST.replace("folders: sweep", "folders: [sweep, lost]"))
    with pytest.raises(ValueError, match="reads folder 'lost', which is not under"):
        results_page(tmp_path / "results")
    assert main(["report", str(tmp_path / "results"), "--markdown"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("phalanx report: error: section 'Coverage against the view radius'")
    assert len(err.strip().splitlines()) == 1
    manifest.unlink()
    with pytest.raises(ValueError, match="no manifest"):
        results_page(tmp_path / "results")
    manifest.write_text("sections:\n  - title: x\n    folders: sweep\n    colour: red\n")
    with pytest.raises(ValueError, match="unknown keys \\['colour'\\]"):
        results_page(tmp_path / "results")
    manifest.write_text("sections:\n  - title: x\n    folders: [[sweep]\n")
    with pytest.raises(ValueError, match="is not valid YAML at line 3"):
        results_page(tmp_path / "results")


def test_methods_run_with_unequal_settings_are_flagged():
    """Algorithms of one env that differ in a key other than their own (``algo.*``) and not
    swept within one algorithm's runs are flagged; swept keys and algorithm values are not."""
    from phalanx.report import RunRecord, unequal_settings

    def run(algo, seed, **config):
        values = {"seed": seed, "algo_name": algo, "algo.lr": 0.1 if algo == "a" else 0.2}
        return RunRecord(
            path=Path(f"{algo}{seed}"),
            summary={"env": "formation", "algo": algo},
            config={**values, **config},
        )

    fair = [run("a", 0, assist="none"), run("a", 1, assist="none"), run("b", 0, assist="none")]
    assert unequal_settings(fair) == []
    unfair = [*fair[:2], run("b", 0, assist="search")]
    (warning,) = unequal_settings(unfair)
    assert warning.startswith("formation: the methods ran with different assist")
    assert "a: 'none'; b: 'search'" in warning
    assert unequal_settings(unfair, shown=["assist"]) == []  # a table column tells it
    swept = [run("a", 0, **{"env.k": 2}), run("a", 0, **{"env.k": 4}), run("b", 0, **{"env.k": 2})]
    assert unequal_settings(swept) == []  # env.k is swept on purpose (it varies within a)
    logged = [run("a", 0, **{"logger.group": "x", "threads": 1}), run("b", 0, threads=2)]
    assert unequal_settings(logged) == []  # how a run is logged or threaded is not a setting
    learner = run("a", 0, **{"train.total_frames": 800})
    learner.summary["frames"] = 800
    bot = run("b", 0, **{"train.total_frames": 200})  # a bot collects no frames
    assert unequal_settings([learner, bot]) == []
    other = run("c", 0, **{"train.total_frames": 400})
    other.summary["frames"] = 400
    assert len(unequal_settings([learner, bot, other])) == 1  # two learners' budgets differ


def test_methods_with_unequal_replay_ratios_are_flagged():
    from phalanx.report import RunRecord, unequal_settings

    def run(algo, *ratios):
        rows = [{"iteration": i + 1, "train/replay_ratio": r} for i, r in enumerate(ratios)]
        summary = {"env": "formation", "algo": algo}
        return RunRecord(path=Path(algo), summary=summary, config={}, metrics=rows)

    bot = RunRecord(path=Path("random"), summary={"env": "formation", "algo": "random"}, config={})
    assert unequal_settings([run("a", 9.0, 2.0), run("b", 2.1), bot]) == []  # the last row counts
    (warning,) = unequal_settings([run("a", 2.0), run("b", 4.0), bot])
    assert "train/replay_ratio a: 2; b: 4" in warning


def test_a_tracks_section_gives_one_table_per_assist_headline_first(tmp_path: Path) -> None:
    """Chapter 5's two tracks: every method (the random policy too) with ``assist=none`` and
    with ``assist=search``; the pure-learning table comes first and no warning flags the
    assist, which the track titles show."""
    job = 0
    for assist in ("search", "none"):
        for algo, coverage in (("mapf_dqn", 0.6), ("maddpg", 0.5), ("random", 0.3)):
            for seed in (0, 1):
                path = tmp_path / "sweep" / str(job)
                bonus = 0.3 if assist == "search" else 0.0
                write_run(path, algo=algo, seed=seed, view=3, coverage=coverage + bonus)
                with open(path / "config.yaml", "a") as handle:
                    handle.write(f"assist: {assist}\n")
                job += 1
    (tmp_path / "sections.yaml").write_text(
        "title: T\nsections:\n  - title: Two tracks\n    folders: sweep\n    tracks: assist\n"
        "    fields: [coverage]\n    tags: []\n"
    )
    page = results_page(tmp_path)
    pure, search = page.split("**`assist=none`** (headline", 1)[1].split("**`assist=search`**")
    assert "| algo | n | coverage | train time (s) |" in pure
    assert "| mapf_dqn | 2 | 0.60 ± 0.00 |" in pure and "| random | 2 | 0.30 ± 0.00 |" in pure
    assert "| mapf_dqn | 2 | 0.90 ± 0.00 |" in search and "| random | 2 | 0.60 ± 0.00 |" in search
    assert "0.90" not in pure and "Not comparable" not in page


def test_the_marl_eval_export_loads_in_marl_evals_own_pipeline(tmp_path: Path) -> None:
    """A chapter-5-like sweep: learners with training-time evaluations, bots without any, and
    a zero-shot tag on every run; marl-eval's data_process_pipeline and
    create_matrices_for_rliable read the export, the tag among the absolute metrics."""
    utils = pytest.importorskip("marl_eval.utils.data_processing_utils")
    for job, (algo, coverage) in enumerate([("mapf_dqn", 0.8), ("maddpg", 0.6), ("random", 0.3)]):
        for seed in (0, 1):
            path = tmp_path / f"{job}_{seed}"
            write_run(path, algo=algo, seed=seed, view=3, coverage=coverage + 0.01 * seed)
            if algo == "random":  # a bot trains nothing: no metrics rows, no frames
                (path / "metrics.csv").unlink()
                summary = json.loads((path / "summary.json").read_text())
                (path / "summary.json").write_text(json.dumps({**summary, "frames": 0}))
    report(tmp_path)
    exported = json.loads((tmp_path / "marl_eval.json").read_text())
    bot = exported["formation"]["default"]["random"]["run_1"]
    # the learners' step grid and the metrics every step has; the bot's final value at each
    assert bot["step_2"] == {"step_count": 30, "coverage": [0.31]}
    processed = utils.data_process_pipeline(exported, metrics_to_normalize=[])
    final, over_steps = utils.create_matrices_for_rliable(processed, "formation", [])
    assert final["mean_coverage"]["random"].mean() == pytest.approx(0.305)
    assert over_steps["mean_coverage"]["mapf_dqn"].shape == (2, 1, 3)  # runs, tasks, steps
    headline = json.loads((tmp_path / "marl_eval_final.json").read_text())
    assert sorted(headline["formation"]) == ["default", "default:x"]
    processed = utils.data_process_pipeline(headline, metrics_to_normalize=[])
    final, _ = utils.create_matrices_for_rliable(processed, "formation", [])
    assert final["mean_coverage"]["mapf_dqn"].shape == (2, 2)  # runs, tasks (with the shape)
    assert final["mean_coverage"]["random"][:, 1].mean() == pytest.approx(0.1525)


def test_a_setting_whose_value_is_a_list_of_mappings_makes_its_own_row(tmp_path: Path) -> None:
    """An ``opponent_schedule`` (a list of mappings) varies between two settings: two rows."""
    _fake_sweep(tmp_path, {("mapf_dqn", 3): [0.5, 0.7, 0.9, 0.3]})
    for job in range(4):
        config = tmp_path / str(job) / "config.yaml"
        start = 200 if job < 2 else 280
        schedule = f"opponent_schedule:\n- from_frames: {start}\n  opponent: self+scripted\n"
        config.write_text(config.read_text() + schedule)
    rows, keys = section_rows(find_runs(tmp_path), {"fields": ["coverage"]})
    assert keys == ["opponent_schedule"]
    assert [row.n for row in rows] == [2, 2]
    assert sorted(row.cells["coverage"][0] for row in rows) == pytest.approx([0.6, 0.6])


def test_the_column_notes_name_the_env_the_final_evaluation_played() -> None:
    class Run:
        def __init__(self, config: dict) -> None:
            self.config = config

    assert _evaluation_env([Run({"env.height": 24})]) == "the training env"
    scheduled = Run({"env_schedule": [{"from_frames": 10}], "eval.env.shape": "x"})
    assert _evaluation_env([scheduled]) == (
        "the evaluation env (the training env of the last `env_schedule` phase with `env.shape=x`)"
    )


def _composed_run(path: Path, overrides: list[str], recorded=(), **changes) -> None:
    """A run folder whose ``config.yaml`` is what ``overrides`` compose today, with ``changes``
    (dotted key -> value) as if it had been made under other presets; its recorded command is
    ``overrides`` and ``recorded``."""
    from omegaconf import OmegaConf

    from phalanx.config import compose, to_saved

    cfg = compose(overrides)
    saved = to_saved(cfg, env_name="formation", algo_name="mapf_dqn")
    for key, value in changes.items():
        OmegaConf.update(saved, key, value)
    path.mkdir(parents=True)
    OmegaConf.save(saved, path / "config.yaml")
    (path / ".hydra").mkdir()
    lines = "".join(f"- {o}\n" for o in [*overrides, *recorded])
    (path / ".hydra" / "overrides.yaml").write_text(lines)
    summary = {"env": "formation", "algo": "mapf_dqn", "seed": 0, "eval": {"coverage": 0.5}}
    (path / "summary.json").write_text(json.dumps(summary))


def test_a_note_says_when_the_recorded_commands_would_not_remake_the_runs(tmp_path: Path):
    from phalanx.report import drift_note

    command = ["env=formation", "algo=mapf_dqn", "seed=0"]
    _composed_run(tmp_path / "today", command)
    assert drift_note(find_runs(tmp_path / "today")) == ""
    _composed_run(tmp_path / "then" / "0", command, **{"algo.target_update_interval": 500})
    _composed_run(tmp_path / "then" / "1", [*command[:2], "seed=1"], assist="search")
    note = drift_note(find_runs(tmp_path / "then"))
    assert "The presets have changed since these runs" in note
    assert "`algo.target_update_interval` (500; today 200)" in note
    assert "`assist` (search; today none)" in note and "seed" not in note
    _composed_run(tmp_path / "gone", command, recorded=["algo.no_such_key=1"])
    assert "no longer compose" in drift_note(find_runs(tmp_path / "gone"))


def test_per_bot_fields_get_readable_headers() -> None:
    assert field_label("win_rate_vs_scripted") == "win rate vs scripted"
    assert field_label("alive_ratio_vs_random") == "alive ratio vs random"
    assert field_label("coverage") == "coverage" and field_label("blind_share") == "blind_share"
