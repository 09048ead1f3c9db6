# Conda environment for every rule (used with --software-deployment-method conda).
# The default set-up (make reproduce) installs the same packages with pip into .venv instead.
channels:
  - conda-forge
  - nodefaults
dependencies:
  - python >=3.11
  - pip
  - pip:
      - -e ../..
