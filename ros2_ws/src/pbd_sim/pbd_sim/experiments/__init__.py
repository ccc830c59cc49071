"""
Experiments that reproduce the seed paper's results with the matching-task domain.

:mod:`pbd_sim.experiments.paper` holds Fig. 4, Fig. 5 and Table II; run them with
``./pbd experiment {fig4,fig5,table2,all} --out results/paper``.
"""
