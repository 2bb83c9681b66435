site_name: hunting_env
site_description: Multi-robot hunting (Belkhouche et al.) as a PettingZoo/Gymnasium environment
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
exclude_docs: |
  *.py
nav:
  - Home: index.md
  - Installation: install.md
  - User guide: guide.md
  - The capture rule (v2): capture.md
  - The paper, reproduced: paper.md
  - Seeded sweep tables: sweep.md
  - Baselines: baselines.md
  - Benchmark: benchmark.md
  - Extending: extending.md
  - Robotics realism: realism.md
  - Training (SB3): training.md
  - Training (RLlib): rllib.md
  - Performance: performance.md
  - Development: development.md
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
