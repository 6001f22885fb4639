# The generalist recipe with and without the ICM, over seeds: for each arm and seed, the
# `curinav evaluate` reports of that run's best.pt (the commands: docs/RESULTS.md, "ICM
# against Entropy over seeds"). Table: curinav seeds-table docs/results/generalist_seeds/runs.yaml
title: "The generalist recipe: ICM+Entropy against Entropy only, over seeds"
arms:
  icm_entropy:  # config/train/generalist_icm_entropy.yaml
    1:  # the first generalist, docs/results/generalization/generalist/generalist_icm_entropy.pt
      maps: docs/results/generalization/generalist/generalist_icm_entropy_eval.json
      heldout: docs/results/generalization/generalist/heldout/generalist_icm_entropy_eval.json
      halls: docs/results/generalization/generalist/halls/generalist_icm_entropy_eval.json
      lds01: docs/results/generalization/generalist/lds01/generalist_icm_entropy_eval.json
    2:  # docs/results/generalist_seeds/icm_entropy_s2/ (the run: run/; the model: generalist_icm_entropy_s2.pt)
      maps: docs/results/generalist_seeds/icm_entropy_s2/generalist_icm_entropy_s2_eval.json
      heldout: docs/results/generalist_seeds/icm_entropy_s2/heldout/generalist_icm_entropy_s2_eval.json
      halls: docs/results/generalist_seeds/icm_entropy_s2/halls/generalist_icm_entropy_s2_eval.json
      lds01: docs/results/generalist_seeds/icm_entropy_s2/lds01/generalist_icm_entropy_s2_eval.json
  entropy:  # config/train/generalist_entropy.yaml
    1:
      maps: docs/results/generalization/entropy/generalist_entropy_eval.json
      heldout: docs/results/generalization/entropy/heldout/generalist_entropy_eval.json
      halls: docs/results/generalization/entropy/halls/generalist_entropy_eval.json
      lds01: docs/results/generalization/entropy/lds01/generalist_entropy_eval.json
    2:  # docs/results/generalist_seeds/entropy_s2/ (the run: run/; the model: generalist_entropy_s2.pt)
      maps: docs/results/generalist_seeds/entropy_s2/generalist_entropy_s2_eval.json
      heldout: docs/results/generalist_seeds/entropy_s2/heldout/generalist_entropy_s2_eval.json
      halls: docs/results/generalist_seeds/entropy_s2/halls/generalist_entropy_s2_eval.json
      lds01: docs/results/generalist_seeds/entropy_s2/lds01/generalist_entropy_s2_eval.json
