# The documentation site: ./run.sh docs builds it into site/ (mkdocs build --strict).
site_name: krondyn
site_description: Closed-form dynamic models of serial robot manipulators (Le, Nguyen & Nguyen 2020)
docs_dir: docs
site_dir: site
strict: true
theme:
  name: readthedocs
  navigation_depth: 3
nav:
  - Home: index.md
  - Quick start: quickstart.md
  - User guide:
      - Conventions: conventions.md
      - The robot file: robot-file.md
      - Built-in robots: robots.md
      - URDF files: urdf.md
      - Fast numeric models: codegen.md
      - Simulation and control: simulation.md
      - Optimal control (CasADi, JAX): optimal-control.md
      - Identification: identification.md
      - Pictures of the arm: visualisation.md
  - The paper:
      - Errata in the printed paper: errata.md
      - The paper's experiment (report): paper/report.md
  - Design:
      - Architecture: architecture.md
      - Benchmarks: benchmarks.md
      - Security and limits: security.md
  - API reference:
      - The flat API (krondyn): api/index.md
      - Symbolic model: api/symbolic.md
      - Numeric models: api/codegen.md
      - Simulation and control: api/sim.md
      - Pictures: api/viz.md
      - Identification: api/ident.md
      - Reading and writing robots: api/io.md
      - Independent plants: api/validate.md
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn
hooks:
  - mkdocs_hooks.py
extra_javascript:
  - js/mathjax-config.js
  - js/mathjax/MathJax.js
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.arithmatex:
      generic: true
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            extensions:
              - mkdocs_hooks.py:KrondynDocstrings
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            members_order: source
            heading_level: 2
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            filters: ["!^_"]
