# ICM against Entropy for the final design (issue 25, item 3): the generalist v2 pair over
# seeds at one budget (81,585,280 env steps): config/train/generalist_v2_icm_entropy.yaml and
# config/train/generalist_v2_entropy.yaml, which differ in icm.enabled alone (64 LSTM cells,
# 8 visit sectors, the dense family, goals to 30 m, the pooled 1-deg scanner). The commands:
# docs/RESULTS.md, "Generalist v2". Table: curinav seeds-table docs/results/generalist_seeds/v2_runs.yaml
title: "Generalist v2, ICM+Entropy against Entropy only, over seeds"
arms:
  icm_entropy:  # config/train/generalist_v2_icm_entropy.yaml
    1:  # docs/results/generalist_seeds/v2_icm_entropy_s1/ (the run: run/; the model: generalist_v2_icm_entropy_s1.pt)
      maps: docs/results/generalist_seeds/v2_icm_entropy_s1/generalist_v2_icm_entropy_s1_eval.json
      heldout: docs/results/generalist_seeds/v2_icm_entropy_s1/heldout/generalist_v2_icm_entropy_s1_eval.json
      halls: docs/results/generalist_seeds/v2_icm_entropy_s1/halls/generalist_v2_icm_entropy_s1_eval.json
      lds01: docs/results/generalist_seeds/v2_icm_entropy_s1/lds01/generalist_v2_icm_entropy_s1_eval.json
    2:  # docs/results/generalist_seeds/v2_icm_entropy_s2/
      maps: docs/results/generalist_seeds/v2_icm_entropy_s2/generalist_v2_icm_entropy_s2_eval.json
      heldout: docs/results/generalist_seeds/v2_icm_entropy_s2/heldout/generalist_v2_icm_entropy_s2_eval.json
      halls: docs/results/generalist_seeds/v2_icm_entropy_s2/halls/generalist_v2_icm_entropy_s2_eval.json
      lds01: docs/results/generalist_seeds/v2_icm_entropy_s2/lds01/generalist_v2_icm_entropy_s2_eval.json
    3:  # docs/results/generalist_seeds/v2_icm_entropy_s3/
      maps: docs/results/generalist_seeds/v2_icm_entropy_s3/generalist_v2_icm_entropy_s3_eval.json
      heldout: docs/results/generalist_seeds/v2_icm_entropy_s3/heldout/generalist_v2_icm_entropy_s3_eval.json
      halls: docs/results/generalist_seeds/v2_icm_entropy_s3/halls/generalist_v2_icm_entropy_s3_eval.json
      lds01: docs/results/generalist_seeds/v2_icm_entropy_s3/lds01/generalist_v2_icm_entropy_s3_eval.json
  entropy:  # config/train/generalist_v2_entropy.yaml
    1:  # docs/results/generalist_seeds/v2_entropy_s1/
      maps: docs/results/generalist_seeds/v2_entropy_s1/generalist_v2_entropy_s1_eval.json
      heldout: docs/results/generalist_seeds/v2_entropy_s1/heldout/generalist_v2_entropy_s1_eval.json
      halls: docs/results/generalist_seeds/v2_entropy_s1/halls/generalist_v2_entropy_s1_eval.json
      lds01: docs/results/generalist_seeds/v2_entropy_s1/lds01/generalist_v2_entropy_s1_eval.json
    2:  # docs/results/generalist_seeds/v2_entropy_s2/
      maps: docs/results/generalist_seeds/v2_entropy_s2/generalist_v2_entropy_s2_eval.json
      heldout: docs/results/generalist_seeds/v2_entropy_s2/heldout/generalist_v2_entropy_s2_eval.json
      halls: docs/results/generalist_seeds/v2_entropy_s2/halls/generalist_v2_entropy_s2_eval.json
      lds01: docs/results/generalist_seeds/v2_entropy_s2/lds01/generalist_v2_entropy_s2_eval.json
    3:  # docs/results/generalist_seeds/v2_entropy_s3/
      maps: docs/results/generalist_seeds/v2_entropy_s3/generalist_v2_entropy_s3_eval.json
      heldout: docs/results/generalist_seeds/v2_entropy_s3/heldout/generalist_v2_entropy_s3_eval.json
      halls: docs/results/generalist_seeds/v2_entropy_s3/halls/generalist_v2_entropy_s3_eval.json
      lds01: docs/results/generalist_seeds/v2_entropy_s3/lds01/generalist_v2_entropy_s3_eval.json
