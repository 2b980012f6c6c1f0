site_name: arm_drake
site_description: The report's 3-DOF arm as Drake diagrams, verified, and its design checked on a real arm
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs
nav:
  - Home: index.md
  - Tutorial: python-api.md
  - User guide:
      - Layers and configuration: configuration.md
      - The model: model.md
      - Control: control.md
      - Experiments: experiments.md
      - Stability margins: margins.md
      - The controller on a processor: digital.md
      - Large motions: large-motions.md
      - Robustness: robustness.md
      - The drivetrain: drivetrain.md
      - Identification: identification.md
      - Animation: animation.md
      - The search: search.md
      - Figures: figures.md
      - Benchmarks: benchmarks.md
      - Tests: tests.md
  - Architecture: architecture.md
  - Report errata: report-errata.md
  - Reliability: reliability.md
  - API reference: api.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            heading_level: 3
            members_order: source
