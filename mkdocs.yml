site_name: flexplate
site_description: Thin flexible plate elements for multibody dynamics
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
nav:
  - Home: index.md
  - Your own plate: tutorial.md
  - Examples: gallery.md
  - Model files: model-format.md
  - Engineering results: results.md
  - Elements: elements.md
  - ANCF elements: ancf.md
  - Dynamics: dynamics.md
  - Large-deformation benchmarks: benchmarks.md
  - Reliability: reliability.md
  - Performance: performance.md
  - The paper's reproduction: reproduction.md
  - Rayleigh-Ritz references: ritz.md
  - Architecture: architecture.md
  - API reference: api.md
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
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
            show_if_no_docstring: false
