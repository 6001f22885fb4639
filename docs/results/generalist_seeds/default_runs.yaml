# The bundled generalist before and after generalist v2 (issue 25, item 4): the first
# generalist (config/train/generalist_icm_entropy.yaml, 16 LSTM cells, kept at
# docs/results/generalization/generalist/generalist_icm_entropy.pt) against the v2
# default (config/train/generalist_v2_icm_entropy.yaml, seed 3, bundled as
# curinav_ros/models/generalist_icm_entropy.pt), on the seeds' sets. One model per arm,
# so no interval. The commands: docs/RESULTS.md, "The default: generalist v2 against the
# first generalist". Table: curinav seeds-table docs/results/generalist_seeds/default_runs.yaml
title: "The bundled generalist: the first one against generalist v2"
arms:
  first_generalist:  # docs/results/generalization/generalist/
    1:
      maps: docs/results/generalization/generalist/generalist_icm_entropy_eval.json
      heldout: docs/results/generalization/generalist/heldout/generalist_icm_entropy_eval.json
      halls: docs/results/generalization/generalist/halls/generalist_icm_entropy_eval.json
      lds01: docs/results/generalization/generalist/lds01/generalist_icm_entropy_eval.json
  generalist_v2:  # docs/results/generalist_seeds/v2_icm_entropy_s3/ (the run: run/)
    3:
      maps: docs/results/generalist_icm_entropy_eval.json
      heldout: docs/results/generalist_seeds/v2_icm_entropy_s3/heldout/generalist_v2_icm_entropy_s3_eval.json
      halls: docs/results/generalist_seeds/v2_icm_entropy_s3/halls/generalist_v2_icm_entropy_s3_eval.json
      lds01: docs/results/generalist_seeds/v2_icm_entropy_s3/lds01/generalist_v2_icm_entropy_s3_eval.json
