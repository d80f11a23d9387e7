site_name: bounding
site_description: Derived dynamics and periodic gaits of a quadruped with a flexible spine
theme:
  name: material
  font: false  # the system's fonts: the site loads nothing from the network (docs/build.py checks)
docs_dir: build/docs
site_dir: build/site
nav:
  - Getting started: index.md
  - Tutorial: tutorial.md
  - Using it: usage.md
  - Gallery: gallery.md
  - The models and what they say: models.md
  - Design atlases: atlas.md
  - Validation: validation.md
  - Reliability: reliability.md
  - Performance: performance.md
  - How it computes: engine.md
  - CLI reference: cli.md
  - API reference: api.md
  - The equations as derived: equations.md
  - Errata in the paper: errata.md
# the equations are MathML, rendered from TeX when the pages are staged (docs/build.py): no MathJax
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            show_source: false
            heading_level: 2
