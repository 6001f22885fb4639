"""What is learned: the actor-critic and ICM networks, their losses and the
normalization of their inputs. Knows nothing of processes, files of a run or
evaluation protocols."""
