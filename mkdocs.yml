site_name: mrta
site_description: Market-based multi-robot task allocation with learned cost factors
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - toc.integrate
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo
extra_css:
  - stylesheets/extra.css
plugins:
  - search
  - gen-files:
      scripts:
        - docs/gen_reference.py
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            show_source: false
            show_root_heading: true
            docstring_style: sphinx
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
exclude_docs: |
  gen_reference.py
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Reference:
      - Configuration: reference/configuration.md
      - Commands: reference/commands.md
      - Errors: reference/errors.md
      - Python API: api.md
  - Models:
      - Physics model: physics.md
      - Navigation: navigation.md
      - Rerun recordings: recordings.md
      - Robot models and mixed teams: robots.md
  - Results:
      - Fig. 5, kinematic: results/fig5-kinematic.md
      - Fig. 5, physics: results/fig5-physics.md
      - Learning and drift: results/learning.md
      - Calibration: results/calibration.md
      - Realistic experiment: results/realistic.md
      - Validation: results/validation.md
  - Performance and Ray: performance.md
  - Extending mrta: extending.md
  - Multi-agent RL environment: rl.md
  - Design: design.md
