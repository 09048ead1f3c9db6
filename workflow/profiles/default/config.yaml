# Default workflow profile (used when snakemake runs from the repository root, through the
# link profiles/default, or with --workflow-profile workflow/profiles/default).
cores: 2
# one failing capture group or evaluation does not stop the others
keep-going: true
# rerun a job when its inputs' times, its parameters (code digests included), its input set,
# its software environment or its rule's code change (Snakemake's default, spelled out)
rerun-triggers: [mtime, params, input, software-env, code]
