"""
The fitted score models of :mod:`.scores` (written by the command below; do not edit).

    python benchmarks/bench_perception.py --fit --scenes 120 --presets none,realistic,hard

16200 readings of 120 scenes per preset (none, realistic, hard),
seeds apart from the benchmark's.
"""
WEIGHTS = {
    ("block", "background_color"): ((14.2717,), 1.3231),
    ("block", "bounding_color"): ((14.7557,), 0.9978),
    ("block", "outside_shape"): ((-51.0069,), 44.9527),
    ("block", "inside_shape"): ((-39.2887,), 35.2692),
    ("block", "size"): ((0.6618, 1.6232), -1.6840),
    ("place", "background_color"): ((13.0395,), 0.8952),
    ("place", "bounding_color"): ((13.0755,), 0.8891),
    ("place", "outside_shape"): ((-44.6354,), 39.6977),
    ("place", "inside_shape"): ((-54.1660,), 48.4782),
    ("place", "size"): ((0.4191, 0.4873), 1.2712),
}
