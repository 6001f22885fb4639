"""How it is learned.

- ``trainer.py``: the A3C coordinator (shared models, the evaluator process,
  checkpoints, resume) and its ``WorkerPool`` protocol: ``LocalWorkers`` run as
  child processes here, ``distributed.RemoteWorkers`` are torchrun ranks behind
  a parameter server. The workers' side of the same split is
  ``shared.ParameterStore``.
- ``worker.py``: the rollout and the A3C + ICM update, with the small classes
  of the goal curriculum and the map rotation.
- ``shared.py``: what the workers of one machine share and how a new run builds
  it (the models, the shared Adam statistics, the counters, the stop flag);
  ``SharedTraining`` is the one-machine ``ParameterStore``.
- ``progress.py``: what a run records (progress.csv, TensorBoard, console,
  run.log); ``rules.py``: what an evaluation decides (learning-rate drop,
  best.pt, early stop).
- ``weight_average.py``: the evaluated weight average.
- ``distributed.py``, ``torchrun.py``: the backend across machines (torch RPC).
"""
