# Usage instructions for the Snakemake workflow catalog ("standardized usage").
usage:
  mandatory-flags:
    desc: >-
      None: `snakemake --cores 2` runs the whole study on the embedded synthetic dataset. Set
      `datasets.sbu.root` in config/config.yaml to add the SBU Kinect Interaction release
      (config/README.md describes every key). Without conda, install the package first
      (`python3 tasks.py reproduce` creates .venv and runs the workflow).
    flags: ""
  software-stack-deployment:
    conda: true
    apptainer: false
    apptainer+conda: false
  report: true
