site_name: subgoal
site_description: Goal-conditioned hierarchical RL in grid worlds - RCVL, RCRL, LRGP, DDQN, DDQN+HER
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - toc.follow
    - content.code.copy
nav:
  - Home: index.md
  - Guides:
      - Worlds: worlds.md
      - Configuration: configuration.md
      - Studies: studies.md
      - Peers (SoRB, HierQ): peers.md
      - Continuous worlds: continuous.md
      - Python API: api.md
  - Results:
      - Overview: results/index.md
      - Main comparison: results/main-comparison.md
      - Long horizons: results/long-horizons.md
      - Peers: results/peers.md
      - Continuous navigation: results/continuous.md
      - Thesis studies: results/thesis-studies.md
      - Speed: results/speed.md
      - Development runs: results/development.md
  - Fidelity:
      - The choices: fidelity.md
      - The measurements in full: fidelity-details.md
  - Reliability: reliability.md
  - Reference:
      - API reference: reference/api.md
      - The thesis in brief: reference/thesis.md
      - The original code in brief: reference/original-code.md
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
