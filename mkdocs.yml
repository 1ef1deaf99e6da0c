site_name: rovo
site_description: Velocity estimates for robot arms from joint positions and torques, with or without a model
docs_dir: docs
strict: true
exclude_docs: |
  hooks/
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Logs as robots write them: logs.md
  - Estimators: estimators.md
  - Choosing an estimator: choosing-an-estimator.md
  - Offline smoothers: smoothers.md
  - Any arm (URDF): urdf-arms.md
  - Identification: identification.md
  - In a control loop: control-loop.md
  - Many logs, and a cluster: many-logs.md
  - A real arm's log: datasets.md
  - Thesis reproduction: thesis.md
  - Benchmarks: benchmarks.md
  - Errors and guarantees: errors.md
  - Conventions and layout: conventions.md
  - CLI reference: cli.md
  - API reference: api.md
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks/cli_reference.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            # the estimators' constructors are made by rovo.observers' @estimator from their declared
            # parameters, which static analysis does not see: their numpydoc Parameters are right all the same
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            members_order: source
            show_if_no_docstring: false
            filters: ["!^_"]
markdown_extensions:
  - admonition
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
