site_name: hapticgym
site_description: Gymnasium environments for learned torque partitioning in hybrid (brake + motor) haptic devices
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
  palette:
    - scheme: default

markdown_extensions:
  - admonition
  - tables
  - attr_list
  - md_in_html
  - footnotes
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.details

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          # .mkdocs/hapticgym/ is a symlink view of the folders as they are installed
          # (envs/ -> hapticgym.envs, ...), so the docstrings are read without importing.
          paths: [.mkdocs]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Devices and physics: devices.md
  - Environments:
      - environments/index.md
      - HybridWall-v0: environments/hybrid-wall.md
      - HybridSpring-v0: environments/hybrid-spring.md
      - HybridButton-v0: environments/hybrid-button.md
      - HybridUnknownStiffness-v0: environments/hybrid-unknown-stiffness.md
      - HybridFreeSpace-v0: environments/hybrid-free-space.md
      - CamForearm-v0: environments/cam-forearm.md
      - CamForearmHybrid-v0: environments/cam-forearm-hybrid.md
  - Use it from your RL library: rl-libraries.md
  - Batched engine: batched.md
  - Baselines: baselines.md
  - Metrics and Z-width: metrics.md
  - Training: training.md
  - Export and model zoo: export.md
  - Calibration: calibration.md
  - Results: results.md
  - Design: design.md
  - API reference:
      - api/index.md
      - Device: api/device.md
      - Environments and wrappers: api/envs.md
      - Metrics and evaluation: api/metrics.md
      - Baselines: api/baselines.md
      - Agents: api/agents.md
      - Calibration: api/calibration.md
  - References: references.md
  - Changelog: changelog.md
