"""Pictures: ER_TINY_RENDERER images, the PNG writer, and the `pbd render` command."""
import argparse

from matplotlib.image import imread
import numpy as np
import pytest

from pbd_sim import matching_task as mt
from pbd_sim.render import write_png
from pbd_sim.world import TabletopWorld


def test_views_show_the_red_and_green_objects(tmp_path):
    with TabletopWorld() as w:
        w.load_scene(mt.sample_scene(mt.PAPER_TASK, np.random.default_rng(0)))
        for view in ("top", "angled"):
            img = w.render(view, 160, 120)
            assert img.shape == (120, 160, 3) and img.dtype == np.uint8
            r, g, b = (img[..., i].astype(int) for i in range(3))
            assert ((r > 150) & (g < 80)).sum() > 50      # red pixels
            assert ((g > 110) & (r < 80)).sum() > 50      # green pixels
        with pytest.raises(ValueError, match="unknown view"):
            w.render("side")


def test_png_writer_round_trips_through_matplotlib(tmp_path):
    img = np.random.default_rng(0).integers(0, 256, size=(7, 11, 3), dtype=np.uint8)
    path = write_png(img, tmp_path / "x.png")
    back = imread(path)                         # matplotlib reads PNG as floats in [0, 1]
    assert np.array_equal(np.round(back * 255).astype(np.uint8), img)
    with pytest.raises(ValueError, match="RGB"):
        write_png(np.zeros((4, 4)), tmp_path / "y.png")


def test_render_command_writes_before_and_after_pictures(tmp_path, capsys):
    from pbd_sim.commands import render as cmd
    parser = argparse.ArgumentParser()
    cmd.add_arguments(parser)
    rc = cmd.main(parser.parse_args(["--seed", "1", "--out", str(tmp_path),
                                     "--width", "64", "--height", "48"]))
    assert rc == 0
    names = sorted(p.name for p in tmp_path.iterdir())
    assert names == ["scene_after_angled.png", "scene_after_top.png",
                     "scene_before_angled.png", "scene_before_top.png"]
    before = imread(tmp_path / "scene_before_top.png")
    after = imread(tmp_path / "scene_after_top.png")
    assert before.shape == (48, 64, 3) and not np.array_equal(before, after)
    assert capsys.readouterr().out.count("placed on") == 5
    assert cmd.main(parser.parse_args(["--task", "nope", "--out", str(tmp_path)])) == 2
