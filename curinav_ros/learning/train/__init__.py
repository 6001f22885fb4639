"""How it is learned: the A3C coordinator (``trainer.py``), the workers that
collect rollouts and push updates (``worker.py``), the shared optimizer, the
evaluated weight average, and the distributed backend over torch RPC
(``distributed.py``, ``torchrun.py``)."""
