"""`curinav seeds-table`: arms over seeds from evaluation reports (torch-free)."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from curinav_ros.cli.main import main
from curinav_ros.core.config import ConfigError
from curinav_ros.learning.experiments.seed_table import SUITE_ROW, seed_table

REPO = Path(__file__).resolve().parent.parent
INDEX = REPO / "docs" / "results" / "generalist_seeds" / "runs.yaml"


def report(path: Path, maps: dict[str, float], bands: dict[str, float] | None = None) -> Path:
    """An evaluation report with these success percentages (and the suite's distance bands)."""
    rows = [{"map": m, "episodes": 100, "success_pct": v, "collision_pct": 0.0} for m, v in maps.items()]
    doc = {"maps": rows, "distance_bands": [
        {"map": SUITE_ROW, "band": b, "episodes": 10, "success_pct": v, "collision_pct": 0.0}
        for b, v in (bands or {}).items()]}  # fmt: skip
    path.write_text(json.dumps(doc))
    return path


def test_the_committed_index_gives_the_committed_reports_numbers(capsys) -> None:
    assert main(["seeds-table", str(INDEX)]) == 0
    out = capsys.readouterr().out
    heldout = REPO / "docs/results/generalization/generalist/heldout/generalist_icm_entropy_eval.json"
    icm = json.loads(heldout.read_text())
    suite = next(r for r in icm["maps"] if r["map"] == SUITE_ROW)["success_pct"]
    far = next(r for r in icm["distance_bands"] if r["band"] == ">= 15")["success_pct"]
    # the first arm's first seed (more seeds add columns after it)
    row = next(line for line in out.splitlines() if line.startswith("| **held-out suite"))
    assert row.split(" | ")[1].split(" / ")[0] == f"{suite:.1f}"
    row = next(line for line in out.splitlines() if line.startswith("| held-out, goals >= 15 m"))
    assert row.split(" | ")[1].split(" / ")[0] == f"{far:.1f}"
    assert re.search(r"\nBetter held-out suite mean: (icm_entropy|entropy) \(\d+\.\d %\)\.\n", out), out
    assert "curinav seeds-table docs/results/generalist_seeds/runs.yaml" in out


@pytest.mark.parametrize(
    "index, table",
    [
        ("runs", "table"),
        ("memory_runs", "memory_table"),
        ("v2_runs", "v2_table"),
        ("default_runs", "default_table"),
    ],
)
def test_each_committed_table_is_what_its_index_gives(index: str, table: str) -> None:
    folder = INDEX.parent
    assert seed_table(folder / f"{index}.yaml") == (folder / f"{table}.md").read_text()


def test_means_intervals_and_overlap_over_three_seeds(tmp_path: Path) -> None:
    arms = {"a": [(95.0, 70.0), (96.0, 71.0), (97.0, 72.0)], "b": [(80.0, 60.0), (81.0, 61.0), (82.0, 75.0)]}
    lines = ["title: t", "arms:"]
    for arm, seeds in arms.items():
        lines.append(f"  {arm}:")
        for seed, (suite, map3) in enumerate(seeds, start=1):
            h = report(tmp_path / f"{arm}{seed}h.json", {SUITE_ROW: suite}, {"0-3": suite})
            m = report(tmp_path / f"{arm}{seed}m.json", {"map3": map3})
            lines.append(f"    {seed}: {{heldout: {h}, maps: {m}}}")
    (tmp_path / "index.yaml").write_text("\n".join(lines) + "\n")
    out = seed_table(tmp_path / "index.yaml")
    # a: 95 / 96 / 97, half-width t(2) 4.303 x std 1 / sqrt(3) = 2.5: 93.5-98.5; b: 78.5-83.5
    suite = ("| **held-out suite (30 maps)** | 95.0 / 96.0 / 97.0 | 96.0 ± 2.5 | "
             "80.0 / 81.0 / 82.0 | 81.0 ± 2.5")
    assert suite + " | no |" in out
    # map3: a 71 ± 2.5, b 65.3 ± 4.303 x 8.39 / sqrt(3) = 20.8: they overlap
    map3 = "| map3, 400 steps | 70.0 / 71.0 / 72.0 | 71.0 ± 2.5 | 60.0 / 61.0 / 75.0 | 65.3 ± 20.8"
    assert map3 + " | yes |" in out
    assert "map1" not in out  # a set no report holds has no row
    assert "Better held-out suite mean: a (96.0 %)" in out


def test_a_bad_index_names_the_file_and_the_entry(tmp_path: Path) -> None:
    index = tmp_path / "index.yaml"
    index.write_text(f"arms:\n  a:\n    1: {{maps: {tmp_path / 'none.json'}}}\n")
    with pytest.raises(ConfigError, match=r"index\.yaml: arms\.a\.1\.maps: no such file .*none\.json"):
        seed_table(index)
    index.write_text("arms:\n  a:\n    1: {curves: x.json}\n")
    with pytest.raises(ConfigError, match=r"arms\.a\.1: expected a mapping of maps, heldout, halls, lds01"):
        seed_table(index)
    index.write_text("arms: []\n")
    with pytest.raises(ConfigError, match=r"index\.yaml: expected a mapping with 'arms'"):
        seed_table(index)
    (tmp_path / "bad.json").write_text("[1, 2]")
    index.write_text(f"arms:\n  a:\n    1: {{maps: {tmp_path / 'bad.json'}}}\n")
    with pytest.raises(ConfigError, match=r"bad\.json: not an evaluation report"):
        seed_table(index)


def test_the_lds01_report_gives_rows_of_its_own_beside_the_nominal_maps(tmp_path: Path) -> None:
    lines = ["arms:", "  a:"]
    for seed, (nominal, lds) in enumerate([(90.0, 80.0), (92.0, 84.0)], start=1):
        m = report(tmp_path / f"m{seed}.json", {"map4": nominal})
        s = report(tmp_path / f"s{seed}.json", {"map4": lds})
        lines.append(f"    {seed}: {{maps: {m}, lds01: {s}}}")
    (tmp_path / "index.yaml").write_text("\n".join(lines) + "\n")
    out = seed_table(tmp_path / "index.yaml")
    assert "| map4, 400 steps | 90.0 / 92.0 | 91.0 ± 12.7 |" in out
    assert "| map4, 400 steps, LDS-01 | 80.0 / 84.0 | 82.0 ± 25.4 |" in out
