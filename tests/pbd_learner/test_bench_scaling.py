"""
benchmarks/bench_scaling.py, small: its demonstrations with mistakes, and a run of it.

The figures themselves are in results/ (they measure speed); here only that it runs with
the options its docstring shows, on a small case, and that its error models put the
mistakes they say.
"""
from pathlib import Path
import subprocess
import sys

from wide_demonstrations import noisy_demonstrations

REPO = Path(__file__).resolve().parents[2]


def moved_blocks(demos, clean) -> int:
    """Count the blocks of ``demos`` put elsewhere than in ``clean`` (the same scenes)."""
    moved = 0
    for (_, _, labels, blocks, _), (_, _, clean_labels, _, _) in zip(demos, clean):
        moved += len({b for b, a, c in zip(blocks, labels, clean_labels) if a != c})
    return moved


def test_a_mistake_rate_moves_blocks_and_changes_nothing_else():
    clean = noisy_demonstrations(40, 12, 3)
    assert noisy_demonstrations(40, 12, 3, mistake_rate=0.0) == clean
    noisy = noisy_demonstrations(40, 12, 3, mistake_rate=0.3)
    assert 5 <= moved_blocks(noisy, clean) <= 40        # about 0.3 of the 60 blocks
    # the same scenes and features: only the labels differ
    assert [(n, r, b, p) for n, r, _, b, p in noisy] == [(n, r, b, p) for n, r, _, b, p in clean]
    assert moved_blocks(noisy_demonstrations(40, 12, 3, mistakes=2), clean) == 2


def test_the_benchmark_runs_with_a_mistake_rate(tmp_path):
    out = tmp_path / "scaling.md"
    done = subprocess.run(
        [sys.executable, str(REPO / "benchmarks" / "bench_scaling.py"),
         "--learners", "robust,robust (200 ms deadline),exact (focus)",
         "--mistake-rate", "0.2", "--features", "30,40", "--seeds", "0", "--demos", "4",
         "--out", str(out)],
        capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    text = out.read_text()
    assert "each placement wrong with probability 0.2" in text.splitlines()[0]
    rows = [line.split(" | ") for line in text.splitlines() if line.startswith("| robust |")]
    assert [(r[1], r[2]) for r in rows] == [("30", "4"), ("40", "4")]
    assert "vs exact (focus) (4 updates)" in rows[0][-1]
    timed = [line.split(" | ") for line in text.splitlines()
             if line.startswith("| robust (200 ms deadline) |")]
    assert [(r[1], r[2]) for r in timed] == [("30", "4"), ("40", "4")]
    assert "vs robust (4 updates)" in timed[0][-1]
