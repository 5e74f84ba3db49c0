# `make docs` builds the documentation and the API reference (from the docstrings) into site/.
site_name: poregrain
site_description: Fluid-filled granular layers under shear (Goren et al. 2011)
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/studies.py  # the studies' reports and figures (studies/) in the site
theme:
  name: mkdocs
nav:
  - Home: index.md
  - User guide: user_guide.md
  - Configuration: config.md
  - Output: output.md
  - Architecture: architecture.md
  - Physics: physics.md
  - Validation: validation.md
  - Reproduction: reproduction.md
  - Loading protocols: protocols.md
  - "Beyond the paper: width": width.md
  - API reference: api.md
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            extensions:
              - docs/hooks/griffe_examples.py:ExampleSections
            docstring_options:
              warn_unknown_params: false  # "a, b: ..." entries document several parameters
              warn_missing_types: false  # types live in the signatures
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: true
            separate_signature: true
