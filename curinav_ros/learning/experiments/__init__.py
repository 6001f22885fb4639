"""Many runs into tables and figures: the paper's campaign (``reproduce.py``),
learning curves and trajectory plots (``plots.py``) and the statistics of
several seeds (``stats.py``)."""
