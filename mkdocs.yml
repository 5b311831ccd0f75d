site_name: bodyexp
site_description: "Body-expansion behaviour of learning robots that speak: the paper reproduced, and beyond it"
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _gen/
theme:
  name: material
  font: false
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.suggest
validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
plugins:
  - search
  - gen-files:
      scripts:
        - docs/_gen/pages.py
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 3
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The paper:
      - The model, choice by choice: model.md
      - The reproduction: reproduction.md
      - Why it differs: reproduction_discussion.md
      - The open choices, one at a time: sensitivity.md
      - The open choices, jointly: readings.md
  - The answer beyond the paper:
      - The answer, confirmed: answer.md
      - Speech acts, symbols and the channel: channel.md
      - More robots and junctions: beyond.md
      - Networks, PPO, VDN, BenchMARL: deep.md
  - Studies: studies/index.md
  - How-to:
      - Run experiments and sweeps: use.md
      - Maps and robots of your own: scenarios.md
      - Communication schemes: schemes.md
      - Extend bodyexp: extend.md
      - Other learning libraries: envs.md
      - Confirm a claim on fresh seeds: confirm.md
      - Open files from others: trust.md
  - Reference:
      - Command line: reference/cli.md
      - Settings: reference/settings.md
      - Python API: reference/api.md
      - Layout of the package: reference/layout.md
