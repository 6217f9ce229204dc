"""``curves.png``'s curves: single-learner names and the per-group names of several learners."""

from __future__ import annotations

from phalanx.outputs import curve, group_curves, plot_curves

ROWS = [
    {"frames": 100.0, "train/team0/td_loss": 0.5, "train/team1/td_loss": 0.7, "train/reward": 1.0},
    {"frames": 200.0, "train/team0/td_loss": 0.4, "train/team1/td_loss": float("nan")},
    {"frames": 300.0, "train/team1/td_loss": 0.6, "train/team0/q_mean": 2.0},
]


def test_group_curves_reads_one_line_per_group_and_skips_gaps():
    groups = group_curves(ROWS, "train/td_loss")
    assert groups == {"team0": ([100.0, 200.0], [0.5, 0.4]), "team1": ([100.0, 300.0], [0.7, 0.6])}
    assert group_curves(ROWS, "train/epsilon") == {}
    assert curve(ROWS, ("train/td_loss",)) is None


def test_plot_curves_draws_the_groups_losses(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    drawn = []
    original = plt.Axes.plot

    def spy(self, *args, **kwargs):
        drawn.append(kwargs.get("label"))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(plt.Axes, "plot", spy)
    path = plot_curves(ROWS, tmp_path / "curves.png", title="t")
    assert path.is_file() and path.stat().st_size > 0
    assert drawn == [None, "team0", "team1"]  # train/reward, then one line per group


def test_plot_curves_falls_back_to_training_coverage_without_evaluations(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    titles = []
    original = plt.Axes.set_title

    def spy(self, label, *args, **kwargs):
        titles.append(label)
        return original(self, label, *args, **kwargs)

    monkeypatch.setattr(plt.Axes, "set_title", spy)
    rows = [{"frames": 100.0 * i, "train/coverage": 0.1 * i, "train/td_loss": 1.0} for i in (1, 2)]
    plot_curves(rows, tmp_path / "curves.png")
    assert titles == ["train/episode_return (not logged)", "train/coverage", "train/td_loss"]


def test_plot_curves_draws_each_bot_of_a_mix_beside_the_pooled_win_rate(tmp_path, monkeypatch):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    drawn = []
    original = plt.Axes.plot

    def spy(self, *args, **kwargs):
        drawn.append((kwargs.get("label"), list(args[1])))
        return original(self, *args, **kwargs)

    monkeypatch.setattr(plt.Axes, "plot", spy)
    rows = [
        {"frames": 100.0, "train/td_loss": 1.0},
        {
            "frames": 200.0,
            "eval/win_rate": 0.5,
            "eval/win_rate_vs_random": 1.0,
            "eval/win_rate_vs_scripted": 0.0,
            "eval/win_rate_std": 0.5,
        },
    ]
    plot_curves(rows, tmp_path / "curves.png")
    assert drawn[:3] == [("pooled", [0.5]), ("vs random", [1.0]), ("vs scripted", [0.0])]
