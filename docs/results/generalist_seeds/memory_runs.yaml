# Memory candidates (issue 25, item 2), over seeds at one budget (81,585,280 env steps),
# all ICM+Entropy: the generalist recipe with the LSTM's 16 cells
# (config/train/generalist_icm_entropy.yaml), "a larger recurrent core" with 64 cells
# (config/train/generalist_lstm64_icm_entropy.yaml) and "a visit memory from odometry"
# added to the 64 cells (config/train/generalist_lstm64_visits_icm_entropy.yaml). The commands: docs/RESULTS.md, "Memory: a larger
# LSTM". Table: curinav seeds-table docs/results/generalist_seeds/memory_runs.yaml
title: "Memory: the generalist recipe with 16 LSTM cells, 64 cells, and 64 cells with the visit memory (ICM+Entropy), over seeds"
arms:
  lstm16:  # config/train/generalist_icm_entropy.yaml (the same runs as runs.yaml's icm_entropy)
    1:  # the first generalist, docs/results/generalization/generalist/generalist_icm_entropy.pt
      maps: docs/results/generalization/generalist/generalist_icm_entropy_eval.json
      heldout: docs/results/generalization/generalist/heldout/generalist_icm_entropy_eval.json
      halls: docs/results/generalization/generalist/halls/generalist_icm_entropy_eval.json
      lds01: docs/results/generalization/generalist/lds01/generalist_icm_entropy_eval.json
    2:  # docs/results/generalist_seeds/icm_entropy_s2/
      maps: docs/results/generalist_seeds/icm_entropy_s2/generalist_icm_entropy_s2_eval.json
      heldout: docs/results/generalist_seeds/icm_entropy_s2/heldout/generalist_icm_entropy_s2_eval.json
      halls: docs/results/generalist_seeds/icm_entropy_s2/halls/generalist_icm_entropy_s2_eval.json
      lds01: docs/results/generalist_seeds/icm_entropy_s2/lds01/generalist_icm_entropy_s2_eval.json
  lstm64:  # config/train/generalist_lstm64_icm_entropy.yaml
    1:  # docs/results/generalist_seeds/lstm64_icm_entropy_s1/ (the run: run/; the model: generalist_lstm64_icm_entropy_s1.pt)
      maps: docs/results/generalist_seeds/lstm64_icm_entropy_s1/generalist_lstm64_icm_entropy_s1_eval.json
      heldout: docs/results/generalist_seeds/lstm64_icm_entropy_s1/heldout/generalist_lstm64_icm_entropy_s1_eval.json
      halls: docs/results/generalist_seeds/lstm64_icm_entropy_s1/halls/generalist_lstm64_icm_entropy_s1_eval.json
      lds01: docs/results/generalist_seeds/lstm64_icm_entropy_s1/lds01/generalist_lstm64_icm_entropy_s1_eval.json
    2:  # docs/results/generalist_seeds/lstm64_icm_entropy_s2/
      maps: docs/results/generalist_seeds/lstm64_icm_entropy_s2/generalist_lstm64_icm_entropy_s2_eval.json
      heldout: docs/results/generalist_seeds/lstm64_icm_entropy_s2/heldout/generalist_lstm64_icm_entropy_s2_eval.json
      halls: docs/results/generalist_seeds/lstm64_icm_entropy_s2/halls/generalist_lstm64_icm_entropy_s2_eval.json
      lds01: docs/results/generalist_seeds/lstm64_icm_entropy_s2/lds01/generalist_lstm64_icm_entropy_s2_eval.json
  lstm64_visits:  # config/train/generalist_lstm64_visits_icm_entropy.yaml
    1:  # docs/results/generalist_seeds/lstm64_visits_icm_entropy_s1/ (its first 12.0 M env steps: pilot_lstm64_visits_s1/)
      maps: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s1/generalist_lstm64_visits_icm_entropy_s1_eval.json
      heldout: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s1/heldout/generalist_lstm64_visits_icm_entropy_s1_eval.json
      halls: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s1/halls/generalist_lstm64_visits_icm_entropy_s1_eval.json
      lds01: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s1/lds01/generalist_lstm64_visits_icm_entropy_s1_eval.json
    2:  # docs/results/generalist_seeds/lstm64_visits_icm_entropy_s2/
      maps: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s2/generalist_lstm64_visits_icm_entropy_s2_eval.json
      heldout: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s2/heldout/generalist_lstm64_visits_icm_entropy_s2_eval.json
      halls: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s2/halls/generalist_lstm64_visits_icm_entropy_s2_eval.json
      lds01: docs/results/generalist_seeds/lstm64_visits_icm_entropy_s2/lds01/generalist_lstm64_visits_icm_entropy_s2_eval.json
