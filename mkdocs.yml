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

hooks:
  - docs/hooks/parameter_tables.py
plugins:
  - search
  # the tutorials: examples/NN_*.py run at build time into docs/tutorials/ (docs/index.md, Tutorials)
  - gallery:
      examples_dirs: examples
      gallery_dirs: docs/tutorials
      filename_pattern: "/[0-9][0-9]_"
      within_subsection_order: FileNameSortKey
      abort_on_example_error: true
      download_all_examples: false
      capture_repr: []  # the printed lines are the output, not the reprs of the last expressions
      image_srcset: []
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

# the gallery's own bookkeeping (md5 sums, pickled code objects): not pages to publish
exclude_docs: |
  tutorials/*.md5
  tutorials/*.pickle
  hooks/

not_in_nav: |
  results/**
  tutorials/mg_execution_times.md

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Tutorials: tutorials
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
