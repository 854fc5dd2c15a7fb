site_name: cslbench
site_description: A bench for meso-scale concrete strut laws (CSL with rate effects and creep), in JAX.
docs_dir: docs
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            members_order: source
            merge_init_into_class: true
            show_if_no_docstring: false

not_in_nav: |
  results/**

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts: concepts.md
  - Equations: equations.md
  - Laws: laws.md
  - Parameters: parameters.md
  - Integrators: integrators.md
  - Lattices: lattices.md
  - Studies: studies.md
  - Command line: cli.md
  - Calibration: calibration.md
  - Extending: extending.md
  - Verification: verification.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Known issues: known-issues.md
  - Notes:
      - Performance decisions: notes/performance-decisions.md
  - API:
      - materials: api/materials.md
      - integrators: api/integrators.md
      - cslbench: api/cslbench.md
