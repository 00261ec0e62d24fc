site_name: beamtracer
site_description: An Interstellar-style relativistic beam tracer in Python (jax, float64)
docs_dir: docs
site_dir: out/site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/generated.py
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            heading_level: 3
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scene files: scene-reference.md
  - Gallery: gallery.md
  - Theory:
      - The rendering equation: theory/rendering-equation.md
      - Null geodesics: theory/geodesics.md
      - Beams: theory/beams.md
      - Redshift and I_nu / nu^3: theory/redshift.md
      - The flat-space limit: theory/flat-limit.md
      - Wormholes: theory/wormholes.md
  - Validation: validation.md
  - Python API: api.md
