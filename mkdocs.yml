site_name: srbp
site_description: Retrieval and classification of multi-person motion with Spatial Relations of Human Body Parts
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
theme:
  name: material
  font: false                # the system's fonts: no request to a font service
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    primary: indigo
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Datasets and formats:
      - datasets/index.md
      - Tables and manifests: datasets/tables.md
      - BVH motion capture: datasets/bvh.md
      - Skeletons, maps and resampling: datasets/skeletons.md
      - Bad input: datasets/bad-input.md
  - The pipeline:
      - pipeline/index.md
      - Features: pipeline/features.md
      - DTW: pipeline/dtw.md
      - Evaluation: pipeline/evaluation.md
      - Report: pipeline/report.md
  - Results on SBU: results-sbu.md
  - Query and models:
      - query/index.md
      - Models and search: query/models.md
      - The inbox and scheduling: query/inbox.md
  - Outputs:
      - outputs/index.md
      - Reading the outputs: outputs/reading.md
  - Running on a cluster: cluster.md
  - Configuration reference: configuration.md
  - Measured figures: measured.md
  - Contributing: contributing.md
  - API reference:
      - api/index.md
      - srbp.features: api/features.md
      - srbp.dtw: api/dtw.md
      - srbp.query: api/query.md
      - srbp.frames and srbp.topology: api/frames.md
      - srbp.datasets: api/datasets.md
      - srbp.evaluate: api/evaluate.md
markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - footnotes
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
hooks:
  - docs/hooks/benchmarks.py
  - docs/hooks/mathml.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            docstring_options:
              warnings: false
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            show_if_no_docstring: false
            filters: ["!^_"]
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
