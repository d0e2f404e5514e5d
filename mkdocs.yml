# The docs site: .venv/bin/mkdocs build --strict (run by .ci/run; warnings are errors);
# .venv/bin/mkdocs serve to read it while editing. Generated parts (CLI, file formats,
# parameters, the model page) come from docs/hooks.py at build time.
site_name: washsim3d
site_description: 3D multibody study of the vibration and walk of front-loading washing machines
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks.py
  results/regenerate.sh
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
hooks:
  - docs/hooks.py
markdown_extensions:
  - admonition
  - def_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            docstring_style: sphinx
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - "Tutorial: your own machine and scenario": tutorial.md
  - Reference:
      - Command line: cli.md
      - What each command gives: commands.md
      - File formats: formats.md
      - Machine parameters: parameters.md
      - Python API: api.md
      - Glossary: glossary.md
      - Code layout: architecture.md
  - The model:
      - The washer model: model.md
      - Force elements and drive: topics/force-elements.md
      - The designed machine: topics/designed-machine.md
      - The laundry load: topics/laundry.md
      - Thesis errata: thesis_errata.md
  - Results:
      - Results (regenerated): results/index.md
      - "Main job: walk_nominal": results/walk_nominal/index.md
      - "Sweep: walk_unbalance": results/walk_unbalance/index.md
      - "Evaluation: held_out_n128": results/held_out_n128/index.md
      - "Evaluation: held_out_n128_more": results/held_out_n128_more/index.md
      - "Sweep: laundry_distribution": results/laundry_distribution/index.md
      - "Sweep: laundry_dependence": results/laundry_dependence/index.md
      - "Evaluation: held_out_laundry": results/held_out_laundry/index.md
  - Studies (dated):
      - SDOF validation: topics/validation.md
      - Walk: topics/walk.md
      - Controllers: topics/controllers.md
      - Spin supervisor: topics/supervisor.md
      - Active control: topics/active-control.md
      - Which control reduces walk: topics/which-control.md
      - Ensembles, evaluate and design: topics/ensembles.md
      - Physics step: topics/physics-step.md
      - Performance: topics/performance.md
      - Reliability: topics/reliability.md
      - Sweeps on a cluster: topics/cluster.md
      - Limits: topics/limits.md
