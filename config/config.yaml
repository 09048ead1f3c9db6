# srbp workflow configuration. Validated against workflow/schemas/config.schema.yaml.
# Every path is relative to the folder you run snakemake in (the repository root).

# Where every output goes: null = results/<name>, one folder per study. The name is `name:`
# when set, else the stems of the config files given after this one (--configfile
# config/config.yaml config/cmu_pairs.yaml: results/cmu_pairs), else default
# (results/default). A path here (e.g. /data/out) is used as it is.
name: null
results: null

# Threads of each heavy job (features, DTW): its Dask workers. Snakemake runs as many jobs at
# once as --cores allows, so 1 keeps both cores of a small machine busy with two jobs (the
# default run has about 60 small jobs; measured in benchmarks/results/workflow.json); raise it
# on a big machine or for a large dataset, where single jobs dominate. Capped at --cores.
threads: 1

# Dask inside a job: null = a local scheduler with the job's threads;
# "tcp://host:8786" = run the job's tasks on that distributed cluster.
dask_scheduler: null

datasets:
  # The embedded procedural dataset: the default, needs no download.
  synthetic:
    enabled: true
    seed: 0
    n_participants: 7
    # 10 of the 21 SBU-like participant pairs (2 sets per fold, 80 sequences): a one-minute
    # demonstration of the whole study; null = all 21 (168 sequences, SBU's layout)
    n_sets: 10
    sequences_per_class: 1
    noise_m: 0.015
    # who acts is drawn at random for every sequence (person A or B; its generator has no
    # fixed roles), as in SBU: the person order says nothing, people are unordered
    people: unordered
    # the one-minute demonstration runs the study with people in file order only; add
    # unordered to run it under both protocols (about 25 s more)
    protocols: [ordered]

  # The SBU Kinect Interaction dataset (clean release, Set 1 of the paper's Table 1).
  # Download it yourself (see README) and name the release folder, the one holding s01s02/ ...
  # It is used when this folder exists.
  sbu:
    root: null
    # the person order of a file does not say who acts (the actor is A in about half of the
    # sequences of every class): unordered = compare under every permutation of the people,
    # keep the smaller DTW distance; ordered = roles fixed (e.g. robot and human)
    people: unordered
    # the study under both protocols: people in file order (the paper's) and unordered
    protocols: [ordered, unordered]

  # The noisy SBU release (Set 2), same layout; used when the folder exists.
  sbu_noisy:
    kind: sbu
    root: null
    people: unordered
    protocols: [ordered, unordered]

# Per-frame feature sets: name -> definition (see README, "Features").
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
  srbp_body:
    kind: srbp
    level: body
    pairs: inter
    step: 0.09
  # the rate of change of JD per frame (velocity: true works with any kind): DTW's warping
  # discards speed, which this restores (punching and pushing differ mostly in speed)
  jd_vel:
    kind: jd
    velocity: true

# What DTW compares: representation name -> feature sets joined frame by frame (optional
# `scales`: one factor per feature set, multiplying its values; default 1; optional
# `transforms`: one per feature set, applied to its per-frame values before the scales /
# weights and the join: none (default) or log1p = log(1 + v), which compresses SRBP's heavy
# tail; part of the matrix's digest, so cached distances are never shared across transforms).
representations:
  jd:
    features: [jd]
  srbp_paper:            # the paper's pose representation: RP + SRBP limb (Section 4.2.4)
    features: [rp, srbp_limb]
  srbp_limb:
    features: [srbp_limb]
  srbp_body:
    features: [srbp_body]
  rp:
    features: [rp]
  srbp_paper_trainweighted:  # the same join, block weights fitted per fold on training data
    features: [rp, srbp_limb]
    weights: train
  srbp_paper_log:        # the paper's join with SRBP limb log-compressed, log(1 + v)
    features: [rp, srbp_limb]
    transforms: [none, log1p]
  jd_vel:                # JD velocity alone
    features: [jd_vel]

dtw:
  window: null           # Sakoe-Chiba window in frames (dtaidistance convention); null = none
  # sequences per side of a tile (one Dask task each); auto = one tile up to 256 sequences on
  # one thread, else about 4 tiles per worker thread (local threads or the distributed
  # cluster's), 32..256 a side. The layout never changes a distance.
  tile_size: auto

# Cross-subject evaluation (5 folds: train on four, test on the fifth). Nothing is fitted on
# the test fold: scalers, kernel widths and C see the training folds only.
evaluation:
  classifiers: [svm_linear, nn1, svm_rbf_dtw]
  # C of the SVMs: chosen per fold by inner leave-one-training-fold-out CV from this grid
  C_grid: [0.01, 0.1, 1, 10, 100]
  # svm_rbf_dtw kernel width: sigma_m = s x median training distance of matrix m, with s
  # chosen jointly with C by the same inner CV (fixed-C sweeps: s alone, at that C); ties go
  # to s = 1, then to the s nearest 1 by ratio (of two equally near, the larger), then to the
  # smallest C. [1] = the median itself (no width search, the former behaviour)
  sigma_grid: [0.5, 1, 2]
  # representations joined in distance space (their standardised DTW-distance vectors)
  combinations:
    jd+srbp_paper: [jd, srbp_paper]
    jd+srbp_paper_trainweighted: [jd, srbp_paper_trainweighted]
    jd+srbp_paper_log: [jd, srbp_paper_log]
    jd+jd_vel: [jd, jd_vel]
  # the rows of Table 1 (and the sweeps of C and window)
  main: [jd, srbp_paper, jd+srbp_paper]
  # The honest best figure, pre-registered (fourth session, issue 12: written into this file
  # and committed before its first run): the nested selection (per outer fold, the candidate
  # with the best inner-CV score on the training folds) over exactly these evaluations x
  # classifiers, all with people unordered, is reported as the pipeline's honest accuracy,
  # whatever it gives. Anything tried beyond it is pre-registered the same way.
  preregistered:
    people: unordered
    evaluations: [jd, srbp_paper, jd+srbp_paper, jd+jd_vel]
    classifiers: [svm_linear, svm_rbf_dtw]

# Parameter sweeps; each value is its own set of jobs, so adding one runs only the new work.
sweeps:
  # sampling resolution of SRBP limb (metres), evaluated as the paper's representation
  # (RP + SRBP limb at that step): Figure 2
  step: [0.03, 0.05, 0.07, 0.09, 0.11, 0.13, 0.15]
  # the representation evaluated at each step (Figure 2's series) and its feature set whose
  # step varies; a point equal to a configured feature set or representation reuses it
  step_representation: srbp_paper
  step_feature_set: srbp_limb
  # fixed SVM C values (instead of the inner-CV choice), for the main representations
  C: [0.1, 1, 10]
  # Sakoe-Chiba DTW windows (frames), for the main representations
  window: [3, 6]

# Report: which dataset's sequences Figure 3 shows (null = the first real dataset in use, e.g.
# sbu when configured, else synthetic) and the representations it draws
report:
  figure3_dataset: null
  figure3_representations: [jd, srbp_body, srbp_limb]
