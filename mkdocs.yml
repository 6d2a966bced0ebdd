site_name: contourfollow
site_description: Stable contour-following control of wheeled mobile robots with a 2D laser scanner
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
validation:
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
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
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
not_in_nav: |
  /lab-notes.md
nav:
  - Home: index.md
  - User guide:
      - The library: guide/library.md
      - Scenarios and runs: guide/scenarios.md
      - Real maps: guide/maps.md
      - Faults: guide/faults.md
      - Campaigns: guide/campaigns.md
      - Replay of logs and bags: replay.md
      - Going to a goal: navigation.md
      - ROS 2: guide/ros2.md
      - Comparisons: guide/comparisons.md
      - Benchmarks: guide/benchmarks.md
      - Examples: guide/examples.md
  - Theory: theory.md
  - The code and its tests: development.md
  - Baselines:
      - The baselines: baselines.md
      - Their tuning: baselines-tuning.md
      - Ablation of the rules: ablation/ABLATION.md
  - API reference:
      - Public API: api/public.md
      - Controller: api/controller.md
      - Simulator: api/sim.md
      - Scenarios: api/scenarios.md
      - Data in and out: api/io.md
      - Replay: api/replay.md
      - Evaluation: api/evaluation.md
