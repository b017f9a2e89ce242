site_name: railtune
site_description: Design rail dampers, and the dB(A) they buy.
docs_dir: docs
site_dir: build/docs  # build/ is git-ignored
exclude_docs: |
  *.py
  __pycache__/
strict: true
theme:
  name: material
  features:
    - navigation.sections
hooks:
  - docs/hooks.py
nav:
  - Home: index.md
  - User guide: guide.md
  - Theory: theory.md
  - How it is checked: checks.md
  - Problem-file reference: problem-file.md
  - Benchmarks: benchmarks.md
  - Extending railtune: extending.md
  - API reference: api.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            heading_level: 3
            members_order: source
            filters: ["!^_"]
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: info
    unrecognized_links: warn
