site_name: cep — the confinement escape problem and SR2L
site_description: A simulator, learners and a paper reproduction for "Scaffolding Reflection in Reinforcement Learning Framework for Confinement Escape Problem"
repo_url: https://github.com/cep-project/cep
docs_dir: docs
hooks:
  - docs/hooks/results_files.py
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: sphinx
            show_source: false
            show_signature_annotations: true
            separate_signature: true
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
nav:
  - Home: index.md
  - The specification: spec.md
  - The simulator: simulator.md
  - Training and evaluation: training.md
  - Planners: planners.md
  - Pursuers: pursuers.md
  - Configuration: configuration.md
  - Reproducing: reproducing.md
  - Deviations: deviations.md
  - Results:
      - results/index.md
      - Table 1: results/table1.md
      - The actor alone: results/actor-alone.md
      - Planners as scaffolds: results/planners.md
      - Harder pursuers: results/pursuers.md
      - The oracle's ceiling: results/oracle.md
      - The strongest evader: results/benchmark.md
      - Pursuers that learn back: results/learn-back.md
      - Tuning-bank studies: results/tuning.md
      - Long horizon: results/long-horizon.md
      - Ablations: results/ablations.md
      - Speed: results/speed.md
  - API reference: api.md
  - Architecture: architecture.md
  - Developing: developing.md
