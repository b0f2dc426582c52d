site_name: sptoolbox
site_description: Reduced-dimensional reinforcement-learning control for singularly perturbed systems, with model-based references and certificates
repo_name: sptoolbox
docs_dir: docs
strict: true
exclude_docs: |
  _hooks.py
  _data/
hooks:
  - docs/_hooks.py

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
  - pymdownx.arithmatex:
      generic: true

# Math: KaTeX, shipped with the site (docs/assets/katex, MIT licence), so pages render offline too.
extra_javascript:
  - javascripts/katex.js
  - assets/katex/katex.min.js
  - assets/katex/contrib/auto-render.min.js
extra_css:
  - assets/katex/katex.min.css

plugins:
  - search
  # Measured numbers come from one generated file (docs/_data/numbers.yml, written by docs/_data/measure.py):
  # a page writes {{ num.paper_plant.Kbar }}, never the number itself. An unknown key fails the build.
  - macros:
      include_yaml:
        - num: docs/_data/numbers.yml
      on_undefined: strict
      on_error_fail: true
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_toc_entry: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: false
            separate_signature: true
            merge_init_into_class: true

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Models and model files: models.md
      - References: references.md
      - Learners and exploration design: learners.md
      - Certificates: certify.md
      - Learning on a real plant: real-plants.md
      - Power systems: power.md
      - Clustered networks: networks.md
      - Output feedback: output.md
      - Gap studies and Dask: gap.md
      - "Failure-mode atlas": atlas.md
      - Teaching: teaching.md
      - Reliability: reliability.md
      - Examples: examples.md
      - Reproducing the paper: reproduce.md
      - Benchmarks: benchmarks.md
      - Limits: limits.md
  - Theory:
      - Overview and notation: theory/index.md
      - Slow and fast subsystems: theory/singular-perturbation.md
      - "Algorithm 1: slow-state ADP": theory/algorithm-1.md
      - "Algorithm 2: output feedback": theory/algorithm-2.md
      - "Networks and Algorithm 3": theory/networks.md
      - Certificates beyond the paper: theory/certificates.md
  - Command line: cli.md
  - API reference:
      - sptoolbox.models: api/models.md
      - sptoolbox.reference: api/reference.md
      - sptoolbox.sim: api/sim.md
      - sptoolbox.learn: api/learn.md
      - sptoolbox.certify: api/certify.md
      - sptoolbox.study: api/study.md
      - sptoolbox.power: api/power.md
      - sptoolbox.experiment: api/experiment.md
      - sptoolbox.paper: api/paper.md
      - sptoolbox.report: api/report.md
      - sptoolbox.errors: api/errors.md
  - Changelog: changelog.md
  - Contributing: contributing.md
