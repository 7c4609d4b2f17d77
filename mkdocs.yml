# The documentation site: the pages of docs/ and an API reference generated from the numpydoc
# docstrings (mkdocstrings). `pip install '.[docs]' && mkdocs build --strict` builds it into
# site/; tests/test_docs.py builds it strictly in the default test suite, so a broken link,
# anchor or cross-reference fails CI.
site_name: hmdyn
site_description: Statics and dynamics of hard-magnetic soft cantilevers
docs_dir: docs
site_dir: site
repo_url: null
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Home: index.md
  - Getting started:
      - Worked example: examples.md
      - Scenario files: scenarios.md
      - Command line and output files: output.md
      - Sweeps: sweeps.md
  - The science:
      - The model: physics.md
      - Method: method.md
      - Validation: validation.md
      - Performance: performance.md
  - The code:
      - Architecture: architecture.md
      - API reference: api.md
      - Reproducing every number: reproduce.md
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
hooks:
  - mkdocs_hooks.py                # the docstrings' Sphinx roles (:class:`X`) shown as code
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]
