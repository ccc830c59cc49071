"""
The fitted score models of :mod:`.scores` (written by the command below; do not edit).

    python benchmarks/bench_perception.py --fit --scenes 120 --presets none,realistic,hard

16200 readings of 120 scenes per preset (none, realistic, hard),
seeds apart from the benchmark's.
"""
WEIGHTS = {
    ("block", "background_color"): ((14.3106,), 1.3090),
    ("block", "bounding_color"): ((14.7635,), 0.9967),
    ("block", "outside_shape"): ((-51.0561,), 45.0119),
    ("block", "inside_shape"): ((-39.2307,), 35.2221),
    ("block", "size"): ((0.6461, 1.6377), -1.7954),
    ("place", "background_color"): ((13.0343,), 0.8942),
    ("place", "bounding_color"): ((13.0693,), 0.8860),
    ("place", "outside_shape"): ((-45.7943,), 40.9213),
    ("place", "inside_shape"): ((-53.8373,), 48.0975),
    ("place", "size"): ((0.4531, 0.4260), 1.3986),
}
