# The API reference and the user guide. Built in CI (.ci/run) with warnings as errors:
#   pip install ".[docs]" && mkdocs build --strict
site_name: heftkit
site_description: Weight, centre of mass and shape of a held object from proprioception, and where a second arm should support it.
docs_dir: docs
site_dir: site
strict: true
nav:
  - Getting started: getting-started.md
  - Command line: cli.md
  - Architecture: architecture.md
  - Reproducing the paper: reproduce.md
  - Behaviour: behaviour.md
  - Robot interface: robot-interface.md
  - MuJoCo robot: mujoco.md
  - Viewer: view.md
  - File formats:
      - LOG.csv and EST.json: formats-log.md
      - CONTACTS.csv: formats-contacts.md
      - PLAN.json: formats-plan.md
      - Object files: formats-object.md
      - Export (URDF, YAML): formats-export.md
  - API reference:
      - heftkit: api/heftkit.md
      - heftkit.estimation: api/estimation.md
      - heftkit.shape: api/shape.md
      - heftkit.surface: api/surface.md
      - heftkit.planning: api/planning.md
      - heftkit.behaviour: api/behaviour.md
      - heftkit.sim: api/sim.md
      - heftkit.io: api/io.md
  - Benchmarks: benchmarks.md
not_in_nav: |
  benchmarks-*.md
validation:
  links:
    not_found: warn
    anchors: info
    unrecognized_links: info
    absolute_links: info
  omitted_files: info
plugins:
  - search
  - mkdocstrings:
      default_handler: python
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
