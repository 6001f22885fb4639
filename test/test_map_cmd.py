"""`curinav map show`."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import box, write_map

from curinav_ros.cli.main import main


def test_map_show_writes_png(tmp_path, capsys):
    out = tmp_path / "sub" / "map1.png"
    assert main(["map", "show", "map1", "-o", str(out), "--pairs", "3", "--seed", "4", "--dpi", "60"]) == 0
    data = out.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    assert str(out) in capsys.readouterr().out
    import matplotlib.image

    img = matplotlib.image.imread(out)
    assert img.shape[0] > 200 and img.shape[1] > 300
    assert np.unique(img.reshape(-1, img.shape[-1]), axis=0).shape[0] > 20  # walls, colours, text


def test_map_show_yaml_path_and_no_pairs(tmp_path):
    yml = write_map(tmp_path, box(1.0, 0.8), name="tiny")
    out = tmp_path / "tiny.png"
    assert main(["map", "show", str(yml), "-o", str(out), "--pairs", "0", "--dpi", "50"]) == 0
    assert out.stat().st_size > 2_000


def test_map_show_unknown_map(tmp_path, capsys):
    code = main(["map", "show", "map9", "-o", str(tmp_path / "x.png")])
    assert code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("curinav map: error: unknown map 'map9'")
    assert not (tmp_path / "x.png").exists()


def test_map_needs_an_action():
    with pytest.raises(SystemExit):
        main(["map"])
