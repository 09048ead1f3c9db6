# A small configuration that runs every rule of the workflow in about a minute (40 synthetic
# sequences, cheap classifiers): `snakemake --cores 2 --directory .test` from the repository
# root writes .test/results/. The tests run it (tests/workflow/test_paths_and_config.py).
results: results
threads: 1
dask_scheduler: null

datasets:
  synthetic:
    seed: 1
    n_sets: 5
    sequences_per_class: 1

features:
  rp:
    kind: rp
  jd:
    kind: jd
  srbp_limb:
    kind: srbp
    level: limb
    pairs: inter
    step: 0.09

representations:
  jd:
    features: [jd]
  rp:
    features: [rp]
  srbp_paper:
    features: [rp, srbp_limb]
  tw:                      # per-fold block weights: rule dtw_folds
    features: [rp, jd]
    weights: train

dtw:
  window: null
  tile_size: 256

evaluation:
  classifiers: [svm_linear, nn1]
  C_grid: [1]
  combinations:
    jd+tw: [jd, tw]
  main: [jd]

sweeps:
  step: [0.15]             # one step-sweep point of its own: rule evaluate
  C: [1]
  window: [4]
  step_representation: srbp_paper
  step_feature_set: srbp_limb

report:
  figure3_dataset: null
  figure3_representations: [jd]
