site_name: repik
site_description: Repeatable inverse kinematics for redundant manipulators
repo_name: repik
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _hooks/
  _scripts/
  *.py

theme:
  name: material
  font: false          # no web fonts from outside: the site reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - toc.follow
  palette:
    - scheme: default
      primary: indigo
      accent: indigo

extra_css:
  - stylesheets/extra.css

hooks:
  - docs/_hooks/build_env.py
  - docs/_hooks/mathml.py
  - docs/_hooks/api_reference.py

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      check_paths: true
  - pymdownx.arithmatex:
      generic: true

plugins:
  - search
  - markdown-exec
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            docstring_section_style: table
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            heading_level: 2
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            merge_init_into_class: true
            show_if_no_docstring: true
            show_submodules: false
            filters: ["!^_"]
            summary:
              attributes: true
              functions: true
              classes: true
              modules: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Tutorials:
      - Reproduce the paper: tutorials/paper.md
      - A Panda from URDF with an obstacle: tutorials/panda.md
      - A UR5 with a tool-axis task to ROS 2: tutorials/ur5-ros.md
      - A sweep on Dask: tutorials/dask-sweep.md
  - How-to:
      - Reproduce section 5 cell by cell: REPRODUCTION.md
      - Robots from URDF, limits and collisions: URDF.md
      - Task spaces (position, pose, tool axis): TASKS.md
      - Time a loop (trajectories): TRAJECTORY.md
      - Look at a loop (viewer): VIEWER.md
      - Compare the methods: COMPARISON.md
      - Run studies at scale: SCALING.md
      - Measure performance: PERFORMANCE.md
  - Reference:
      - Command line: reference/cli.md
      - API:
          - repik: reference/api/index.md
          - repik.robots: reference/api/robots.md
          - repik.loops: reference/api/loops.md
          - repik.tasks: reference/api/tasks.md
          - repik.constraints: reference/api/constraints.md
          - repik.trajectory: reference/api/trajectory.md
          - repik.viewer: reference/api/viewer.md
          - repik.studies: reference/api/studies.md
  - Development:
      - Architecture: ARCHITECTURE.md
