site_name: fluidrod
site_description: Fluid-mechanical compliant bending actuators, and cochlear-implant carriers that insert without touching the walls
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Getting started: index.md
  - Tutorial: tutorial.md
  - The patient, step by step: patient.md
  - The model and our readings: model.md
  - The cochlea in 3D: model3d.md
  - Calibration: calibration.md
  - Trials: trial.md
  - Glossary: glossary.md
  - File formats:
      - Design and anatomy files, tables, JSON: formats.md
      - The anatomy file: anatomy-file.md
  - Command line: cli.md
  - Python API: api.md
  - The inner loops: kernels.md
  - Benchmarks:
      - Overview: benchmarks/README.md
      - Results: benchmarks/results.md
      - The design search: benchmarks/design_search.md
      - The 3D lumen: benchmarks/lumen3d.md
      - Trials: benchmarks/trial.md
      - Robust design: benchmarks/robust_design.md
      - Calibration: benchmarks/calibration.md
      - Cross-check with PyElastica: benchmarks/crosscheck.md
      - Out of the plane vs PyElastica: benchmarks/out_of_plane_check.md
      - Start-up: benchmarks/startup.md
hooks:
  - docs/_hooks/fluidrod_docs.py
exclude_docs: |
  _hooks/
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
markdown_extensions:
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
