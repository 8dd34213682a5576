"""The validation suite (``walker-mj validate``): the project's claims, run on the installed engines.

``claims`` (what is claimed, its settings, tolerance and why), ``measures`` (the runs), ``references``
(the committed outputs per engine version, ``reports/versions/``), ``suite`` (run, compare, print).
"""
