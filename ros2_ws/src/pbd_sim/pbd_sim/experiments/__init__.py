"""
The experiments: three suites of pure jobs, run by one runner on local processes or a cluster.

:mod:`.paper` (Fig. 4, Fig. 5 and Table II of the seed paper; ``./pbd experiment``, its
report in :mod:`.report`), :mod:`.beyond` (the learners compared, ``./pbd compare``) and
:mod:`.mistakes` (teaching with mistakes, ``./pbd compare --suite mistakes``) each make a
list of jobs and hand it to :class:`.runner.Workers`, which also makes every generator the
jobs draw from. No suite imports another; what they share is in :mod:`.runner`,
:mod:`.recovery` and :mod:`.camera_rig` (the camera observer: a demonstration rendered in a
worker's pybullet world and perceived; ``./pbd compare --observer camera`` runs the mistakes
suite's learners with it, :mod:`.mistakes.camera`).
"""
