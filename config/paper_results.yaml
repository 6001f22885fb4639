# The paper's reported results (Zhelo et al. 2018, Tables I and II; SPEC.md
# "The paper's results"), on the authors' maps, which are lost. Used only to
# print them beside the reproduction's own numbers (curinav reproduce).
# success: %, steps: mean and std over all episodes; null: not reported.
table1:  # trained and tested on Map1
  a3c_minus: {success: 88.3, steps_mean: 173.1, steps_std: 123.3}
  entropy: {success: 96.7, steps_mean: 102.2, steps_std: 90.2}
  icm: {success: 98.7, steps_mean: 91.2, steps_std: 62.5}
  icm_entropy: {success: 100.0, steps_mean: 75.2, steps_std: 52.1}
  a3c_minus_nolstm: {success: null, steps_mean: null, steps_std: null}
  entropy_nolstm: {success: 34.3, steps_mean: null, steps_std: null}
  icm_nolstm: {success: 65.7, steps_mean: null, steps_std: null}
  icm_entropy_nolstm: {success: 73.3, steps_mean: null, steps_std: null}
table2:  # trained on Map1, success % on the unseen maps (variants with LSTM)
  a3c_minus: {map2: 66.0, map3: 51.3, map4: 44.3}
  entropy: {map2: 85.3, map3: 69.7, map4: 34.3}
  icm: {map2: 87.7, map3: 63.7, map4: 45.0}
  icm_entropy: {map2: 82.7, map3: 72.7, map4: 55.0}
