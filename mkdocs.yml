site_name: semiotics
site_description: Sign-based world models, Datalog inference over them, and agent-space transfer learning
docs_dir: docs
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.highlight
  palette:
    scheme: default
hooks:
  - docs/gen_cli.py
exclude_docs: |
  gen_cli.py
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.details
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            show_if_no_docstring: false
nav:
  - Home: index.md
  - Tutorial: tutorial/index.md
  - How-to guides:
      - Install: howto/install.md
      - Gymnasium and PettingZoo: howto/envs.md
      - Several agents: howto/teams.md
      - Settings from the command line and sweeps: howto/sweeps.md
      - Personal meaning: howto/personal-meaning.md
      - Experience as transition rules: howto/transitions.md
      - Export to a classical planner, plan over signs: howto/pddl.md
      - Your own correspondence relation: howto/correspondence.md
      - Saved tables and transfer: howto/tables.md
      - Plots: howto/plots.md
      - Compare arms and replicates: howto/compare.md
      - Limits and hostile input: howto/limits.md
  - Reference:
      - The language of signs: reference/language.md
      - Settings: reference/settings.md
      - Datalog semantics: reference/datalog.md
      - Aggregates and arithmetic in heads: reference/aggregates.md
      - Errors and their codes: reference/errors.md
      - Command line: reference/cli.md
      - Python API: reference/api.md
      - Output files: reference/outputs.md
  - Results:
      - Overview: results/index.md
      - The paper, reproduced: results/paper.md
      - Beyond the paper: results/beyond.md
      - Meaning: results/meaning.md
      - Personal meaning: results/personal_meaning.md
      - World-model quality: results/world-model.md
      - Planning over signs: results/planning.md
      - How far transfer carries: results/transfer.md
      - Several agents: results/team.md
      - Open questions: results/questions.md
      - Full metric tables, the paper's experiments: metrics.md
      - Full metric tables, beyond the paper: beyond_metrics.md
  - Explanation:
      - The sign model: explanation/signs.md
      - Interpretations of the paper: explanation/interpretations.md
      - The world model: explanation/world-model.md
      - Planning over signs: explanation/planning.md
      - Design: explanation/design.md
      - Layout: explanation/layout.md
      - Performance: explanation/performance.md
