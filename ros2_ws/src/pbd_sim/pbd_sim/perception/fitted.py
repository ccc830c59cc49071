"""
The fitted score models of :mod:`.scores` (written by the command below; do not edit).

    python benchmarks/bench_perception.py --fit --scenes 120 --presets none,realistic,hard

16200 readings of 120 scenes per preset (none, realistic, hard),
seeds apart from the benchmark's.
"""
WEIGHTS = {
    ("block", "background_color"): ((13.2139,), 0.9637),
    ("block", "bounding_color"): ((14.8068,), 1.1006),
    ("block", "outside_shape"): ((-51.0953,), 45.0251),
    ("block", "inside_shape"): ((-86.4970, -32.8277), 77.2568),
    ("block", "size"): ((0.6619, 1.6232), -1.6839),
    ("place", "background_color"): ((13.0297,), 0.8904),
    ("place", "bounding_color"): ((13.0920,), 0.8889),
    ("place", "outside_shape"): ((-44.6354,), 39.6977),
    ("place", "inside_shape"): ((-51.5366, -45.6420), 47.1241),
    ("place", "size"): ((0.4191, 0.4873), 1.2712),
}
