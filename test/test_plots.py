"""`curinav plot` and `curinav plot-episodes`: PNGs from a fake run and a random checkpoint."""

from __future__ import annotations

import math

import matplotlib.colors
import numpy as np
import pytest

from curinav_ros.cli.main import main
from curinav_ros.learning.experiments import plots
from curinav_ros.learning.experiments.plots import aggregate, read_run
from curinav_ros.learning.train.trainer import PROGRESS_FIELDS
from curinav_ros.model.checkpoint import save_random_policy

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def fake_run(directory, variant, steps, reward_offset=0.0):
    directory.mkdir(parents=True)
    (directory / "config.yaml").write_text(f"variant: {variant}\nrun: {{seed: 1}}\n")
    lines = [",".join(PROGRESS_FIELDS)]
    for s in steps:
        row = {k: 0.0 for k in PROGRESS_FIELDS}
        row.update(env_steps=s, updates=s // 50, avg_reward=s / 1000 + reward_offset, avg_steps=400 - s / 100)
        lines.append(",".join(str(row[k]) for k in PROGRESS_FIELDS))
    (directory / "progress.csv").write_text("\n".join(lines) + "\n")
    return directory


def test_plot_groups_runs_by_variant(tmp_path, capsys, monkeypatch):
    runs = [
        fake_run(tmp_path / "a1", "icm_entropy", [0, 1000, 2000, 3000]),
        fake_run(tmp_path / "b1", "a3c_minus", [0, 2000, 4000], 0.5),
        fake_run(tmp_path / "a2", "icm_entropy", [0, 1500, 2500], 1.0),
        fake_run(tmp_path / "a3", "icm_entropy", [500, 2000, 4000], -1.0),
    ]
    figures = []
    real_save = plots._save

    def keep(fig, output, dpi):  # the figure as drawn, before plot_curves closes it
        figures.append(fig)
        return real_save(fig, output, dpi)

    monkeypatch.setattr(plots, "_save", keep)
    out = tmp_path / "figs" / "curves.png"
    assert main(["plot", *map(str, runs), "-o", str(out)]) == 0
    assert out.read_bytes().startswith(PNG_MAGIC)
    assert str(out) in capsys.readouterr().out
    (fig,) = figures
    # the default panels: validation success first, then the paper's two curves
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in shown] == [plots.COLUMN_LABELS[c] for c in plots.PLOT_COLUMNS]
    assert plots.PLOT_COLUMNS[0] == "success_ratio"
    reward_ax = shown[1]
    # one line per variant (in first-seen order), interleaved runs grouped by config.yaml's variant
    labels = [line.get_label() for line in reward_ax.get_lines()]
    assert labels == ["icm_entropy (n=3; mean ± t·SEM)", "a3c_minus (n=1; 3 evaluations)"]
    icm, single = reward_ax.get_lines()
    x, y = icm.get_data()
    assert x[0] == 500 and x[-1] == 2500  # the overlap of the three icm_entropy runs
    np.testing.assert_allclose(y, x / 1000)  # mean of offsets 0, +1, -1
    assert icm.get_marker() in ("None", None, "")
    # the single run: its own three evaluations, each a marker, not a 200-point line
    x, y = single.get_data()
    np.testing.assert_allclose(x, [0, 2000, 4000])
    np.testing.assert_allclose(y, x / 1000 + 0.5)
    assert single.get_marker() == "o"
    # a band only for the group of three; none for the single run
    bands = reward_ax.collections
    assert len(bands) == 1
    assert tuple(bands[0].get_facecolor()[0][:3]) == pytest.approx(matplotlib.colors.to_rgb(icm.get_color()))
    title = fig._suptitle.get_text()
    assert "95% CI of the mean" in title and "markers: the evaluations of a single run" in title
    assert "min–max" not in title  # no variant of two runs here


def test_plot_columns_one_panel_each(tmp_path, monkeypatch):
    """`--columns`: any progress.csv columns, one panel per column with its own values."""
    run = fake_run(tmp_path / "r", "icm_entropy_paper", [0, 1000, 2000])
    lines = (run / "progress.csv").read_text().splitlines()
    head = lines[0].split(",")
    for i, value in ((1, "0.5"), (2, "0.9"), (3, "0.7")):  # turn_ratio per evaluation
        row = lines[i].split(",")
        row[head.index("turn_ratio")] = value
        lines[i] = ",".join(row)
    (run / "progress.csv").write_text("\n".join(lines) + "\n")
    figures = []
    real_save = plots._save
    monkeypatch.setattr(plots, "_save", lambda fig, out, dpi: figures.append(fig) or real_save(fig, out, dpi))
    out = tmp_path / "diag.png"
    columns = ["success_ratio", "turn_ratio", "avg_steps"]
    assert main(["plot", str(run), "-o", str(out), "--columns", *columns]) == 0
    (fig,) = figures
    shown = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in shown] == [plots.COLUMN_LABELS[c] for c in columns]
    x, y = shown[1].get_lines()[0].get_data()
    np.testing.assert_allclose(x, [0, 1000, 2000])
    np.testing.assert_allclose(y, [0.5, 0.9, 0.7])
    x, y = shown[2].get_lines()[0].get_data()
    np.testing.assert_allclose(y, 400 - x / 100)
    title = fig._suptitle.get_text()  # one run: no shaded band to explain
    assert "shaded" not in title and "markers: the evaluations of a single run" in title


def test_plot_unknown_column_is_a_clear_error(tmp_path, capsys):
    run = fake_run(tmp_path / "r", "v", [0, 10])
    assert main(["plot", str(run), "-o", str(tmp_path / "c.png"), "--columns", "avg_reward", "nope"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "missing column(s) nope" in err
    assert not (tmp_path / "c.png").exists()


def test_aggregate_bands(tmp_path):
    offsets = [0.0, 1.0, 5.0]
    runs = [read_run(fake_run(tmp_path / f"r{i}", "v", [0, 1000, 2000], o)) for i, o in enumerate(offsets)]
    grid, mean, low, high, band = aggregate(runs, "avg_reward", points=5)
    assert grid[0] == 0 and grid[-1] == 2000
    half = 4.303 * np.std(offsets, ddof=1) / math.sqrt(3)  # Student t, 2 dof, as in the tables
    np.testing.assert_allclose(mean, grid / 1000 + 2.0)
    np.testing.assert_allclose(high - mean, half)
    np.testing.assert_allclose(mean - low, half)
    assert "t·SEM" in band
    grid, mean, low, high, band = aggregate(runs[:2], "avg_reward", points=5)
    np.testing.assert_allclose(low, grid / 1000)
    np.testing.assert_allclose(high, grid / 1000 + 1.0)
    assert "min" in band


def test_common_grid_is_the_overlap(tmp_path):
    short = read_run(fake_run(tmp_path / "s", "v", [0, 1000]))
    runs = [short, read_run(fake_run(tmp_path / "l", "v", [0, 5000]))]
    grid, *_ = aggregate(runs, "avg_steps")
    assert grid[0] == 0 and grid[-1] == 1000


def test_variant_falls_back_to_directory_name(tmp_path):
    run = fake_run(tmp_path / "myrun", "x", [0, 10])
    (run / "config.yaml").unlink()
    assert read_run(run).variant == "myrun"


def test_run_without_progress_is_a_clear_error(tmp_path, capsys):
    good = fake_run(tmp_path / "good", "v", [0, 10])
    empty = tmp_path / "empty"
    empty.mkdir()
    assert main(["plot", str(good), str(empty), "-o", str(tmp_path / "c.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(empty) in err and "no progress.csv" in err
    assert not (tmp_path / "c.png").exists()


def test_header_only_progress_is_a_clear_error(tmp_path, capsys):
    run = fake_run(tmp_path / "new", "v", [])
    assert main(["plot", str(run), "-o", str(tmp_path / "c.png")]) == 2
    assert "no evaluations recorded yet" in capsys.readouterr().err


def test_missing_run_directory(tmp_path, capsys):
    assert main(["plot", str(tmp_path / "nope"), "-o", str(tmp_path / "c.png")]) == 2
    assert "no such run directory" in capsys.readouterr().err


def test_plot_episodes_png(tmp_path, capsys):
    ckpt = tmp_path / "random.pt"
    save_random_policy(ckpt, seed=3)
    out = tmp_path / "traj.png"
    args = ["--model", str(ckpt), "--map", "map1", "--episodes", "3", "-o", str(out)]
    assert main(["plot-episodes", *args]) == 0
    assert out.read_bytes().startswith(PNG_MAGIC)
    printed = capsys.readouterr().out
    counts = [int(printed.split(kind)[1].split(",")[0]) for kind in ("success ", "collision ", "timeout ")]
    assert sum(counts) == 3


def test_plot_episodes_bad_checkpoint(tmp_path, capsys):
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"\x00" * 64)
    assert main(["plot-episodes", "--model", str(bad), "-o", str(tmp_path / "t.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "truncated or corrupt" in err


@pytest.mark.parametrize("episodes", ["0", "-2"])
def test_plot_episodes_bad_count(tmp_path, capsys, episodes):
    ckpt = tmp_path / "random.pt"
    save_random_policy(ckpt)
    args = ["--model", str(ckpt), "--episodes", episodes, "-o", str(tmp_path / "t.png")]
    assert main(["plot-episodes", *args]) == 2
    assert "--episodes" in capsys.readouterr().err


def test_plot_episodes_takes_the_evaluation_options(tmp_path, capsys):
    """--goal-distance / --max-steps / --sensor draw what `curinav evaluate` with the same
    options runs: the same episodes, the same outcomes."""
    from curinav_ros.learning.eval.report import evaluate_checkpoint

    ckpt = tmp_path / "random.pt"
    save_random_policy(ckpt, seed=3)
    out = tmp_path / "hall.png"
    opts = ["--goal-distance", "2:6", "--max-steps", "auto", "--sensor", "lds01"]
    args = ["--model", str(ckpt), "--map", "validation/hall", "--episodes", "4", "-o", str(out), *opts]
    assert main(["plot-episodes", *args]) == 0
    assert out.read_bytes().startswith(PNG_MAGIC)
    printed = capsys.readouterr().out
    counts = {k: int(printed.split(k + " ")[1].split(",")[0]) for k in ("success", "collision", "timeout")}
    (row,) = evaluate_checkpoint(
        ckpt, ["validation/hall"], episodes=4, goal_distance=(2.0, 6.0), max_steps="auto", sensor="lds01"
    ).rows
    assert counts["collision"] == round(row["collision_pct"] * 4 / 100)
    assert counts["timeout"] == round(row["timeout_pct"] * 4 / 100)
    assert main(["plot-episodes", *args[:-6], "--goal-distance", "40:50", "-o", str(out)]) == 2
    assert "40" in capsys.readouterr().err


def test_plot_episodes_solved_by_draws_episodes_one_model_fails_and_the_other_solves(tmp_path, capsys):
    """--solved-by: the episodes drawn are exactly those `curinav evaluate` scores as failed
    by --model and solved by the other model, in order, at most --show of them."""
    from curinav_ros.learning.eval.evaluation import evaluate
    from curinav_ros.learning.eval.report import evaluation_config, evaluation_episodes
    from curinav_ros.model.checkpoint import build_models, load_checkpoint
    from curinav_ros.runtime import default_model_path

    random_policy = tmp_path / "random.pt"
    save_random_policy(random_policy, seed=3)
    out = tmp_path / "pairs.png"
    args = ["--model", str(random_policy), "--solved-by", str(default_model_path()), "--map", "map1",
            "--episodes", "8", "--show", "2", "-o", str(out)]  # fmt: skip
    assert main(["plot-episodes", *args]) == 0
    assert out.read_bytes().startswith(PNG_MAGIC)
    shown = [int(part.split(" ")[0]) for part in capsys.readouterr().out.split("episode ")[1:]]
    success = {}
    for name, path in (("random", random_policy), ("solver", default_model_path())):
        data = load_checkpoint(path)
        model, _ = build_models(data)
        sim = evaluation_config(data["train_config_obj"].sim, None, None)
        success[name] = evaluate(model, "map1", evaluation_episodes("map1", 8, None), sim).success
    want = [i for i in range(8) if not success["random"][i] and success["solver"][i]][:2]
    assert want and shown == want
    # the other way round there is none (the random policy solves nothing the generalist fails)
    swapped = ["--model", str(default_model_path()), "--solved-by", str(random_policy), *args[4:]]
    assert main(["plot-episodes", *swapped]) == 2
    assert "is failed by generalist_icm_entropy.pt and solved by random.pt" in capsys.readouterr().err
