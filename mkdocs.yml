# The API reference, built from the docstrings (NumPy style) by mkdocstrings:
#   pip install -e '.[docs]' && mkdocs build --strict --site-dir /tmp/granjam-site
# CI builds it with --strict (every warning, a docstring griffe cannot read included, is
# an error). The site is not committed. Only docs/api/ is a page of the site; the prose
# of docs/reference/ is read in the repository.
site_name: granjam API reference
docs_dir: docs/api
exclude_docs: |
  *.py
strict: true
nav:
  - Overview: index.md
  - Values of a job: values.md
  - Deposits and taps: simulation.md
  - Discharges and jamming: discharge.md
  - Arches and measures: analysis.md
  - Studies: study.md
  - Files: io.md
  - Figures and animations: plots.md
  - The paper and its reproduction: paper.md
  - The reference kernel: reference.md
theme:
  name: mkdocs
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            extensions:
              - docs/api/sphinx_roles.py:SphinxRoles
            docstring_style: numpy
            filters: public
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            heading_level: 2
