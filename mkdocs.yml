# The documentation site: pip install '.[docs]' && mkdocs serve (http://127.0.0.1:8000)
# .ci/run builds it with mkdocs build --strict: a broken link or a missing page is an error.
site_name: sspm
site_description: Modal-space decoupled design of symmetric spatial parallel mechanisms (Stewart-Gough platforms) with passive-joint damping
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      toggle: {icon: material/brightness-7, name: Dark mode}
    - scheme: slate
      toggle: {icon: material/brightness-4, name: Light mode}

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
  - pymdownx.inlinehilite
  - pymdownx.superfences

# MathJax 3 renders the $...$ / $$...$$ maths (arithmatex, generic): viewing needs a network, building does not
extra_javascript:
  - javascripts/mathjax.js
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]   # this checkout's sspm_cli, not an installed copy
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 2
            members_order: source
            filters: ["!^_"]

validation:
  omitted_files: info
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

not_in_nav: |
  /javascripts/

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Commands:
      - optimize: commands/optimize.md
      - tradeoff: commands/tradeoff.md
      - evaluate: commands/evaluate.md
      - map: commands/map.md
      - tolerance: commands/tolerance.md
      - sweep: commands/sweep.md
      - simulate: commands/simulate.md
      - export: commands/export.md
      - init, configs, schema: commands/configs.md
  - Guides:
      - The optimiser: optimizer.md
      - Input rules: input-rules.md
      - The model: model.md
      - Validation: validation.md
  - Development:
      - Development: development.md
      - Performance: performance.md
  - Reference:
      - Config keys: reference/configs.md
      - Specs: reference/specs.md
      - Command line: reference/cli.md
      - Python API: reference/api.md
