# srbp workflow configuration. Validated against workflow/schemas/config.schema.yaml.
# Every path is relative to the folder you run snakemake in (the repository root).

# Where every output goes.
results: results

# Threads for each heavy job (features, DTW). Snakemake caps them at --cores.
threads: 2

# Dask inside a job: null = a local scheduler with the job's threads;
# "tcp://host:8786" = run the job's tasks on that distributed cluster.
dask_scheduler: null

datasets:
  # The embedded procedural dataset: the default, needs no download.
  synthetic:
    enabled: true
    seed: 0
    n_participants: 7
    sequences_per_class: 1
    noise_m: 0.015

  # The SBU Kinect Interaction dataset (clean release, Set 1 of the paper's Table 1).
  # Download it yourself (see README) and name the release folder, the one holding s01s02/ ...
  # It is used when this folder exists.
  sbu:
    root: null

  # The noisy SBU release (Set 2), same layout; used when the folder exists.
  sbu_noisy:
    kind: sbu
    root: null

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
