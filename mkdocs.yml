site_name: frontier-gym
site_description: Fast exploration environments for reinforcement learning, with probabilistic maps and real-time frontier detection.
repo_url: https://github.com/frontier-gym/frontier-gym
repo_name: frontier-gym/frontier-gym
edit_uri: edit/main/docs/
copyright: Copyright the frontier-gym authors. MIT OR Apache-2.0.

docs_dir: docs
site_dir: target/site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - content.code.copy
    - search.highlight
    - toc.follow
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - media: "(prefers-color-scheme: dark)"
      scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      # CHANGELOG.md lives at the repository root; docs/changelog.md includes it.
      base_path: ["."]
      check_paths: true

hooks:
  - docs/hooks.py

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          # Read statically: py/frontier_gym, and the compiled module through _core.pyi.
          paths: [py]
          options:
            allow_inspection: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            members_order: source
            docstring_section_style: list
            separate_signature: true
            show_signature_annotations: true
            filters: ["!^_"]
            heading_level: 2

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Environments:
      - One robot (ExploreEnv): environments/explore.md
      - Vector environments: environments/vector.md
      - Several robots (PettingZoo): environments/multi-robot.md
      - Scenarios: environments/scenarios.md
  - Topics:
      - Map files: topics/map-files.md
      - Map datasets: topics/map-datasets.md
      - Frontier detectors: topics/frontier-detectors.md
      - Explorable area and episode ends: topics/episode-ends.md
      - Safe-region frontiers: topics/safe-region.md
      - Pose noise: topics/pose-noise.md
      - Team baselines and evaluation: topics/teams-and-evaluation.md
      - Training with SB3: topics/training-sb3.md
      - Privileged teachers: topics/teacher.md
      - A learned gain: topics/learned-gain.md
      - A learned lookahead: topics/learned-lookahead.md
      - RLlib and clusters: topics/rllib.md
      - Benchmark protocol: topics/benchmark.md
      - Command line: topics/cli.md
      - Safety: topics/safety.md
      - Development: topics/development.md
  - Results:
      - results/index.md
      - Hotel and the n experiment: results/hotel.md
      - Benchmark: results/benchmark.md
      - Learned policies: results/learned-policies.md
      - Speed: results/speed.md
      - Generated maps: results/generated-maps.md
      - The privileged teachers: results/teacher.md
      - The learned gain: results/learned-gain.md
      - The learned lookahead: results/learned-lookahead.md
  - Reference:
      - Python API: reference/api.md
      - Configuration reference: reference/config.md
  - Changelog: changelog.md
