"""How well it learned: the fixed, seeded episode sets, the held-out maps
(``heldout.py``), greedy evaluation of a model (``evaluation.py``), the report
of a checkpoint (``report.py``) and diagnostics of a policy's behaviour."""
