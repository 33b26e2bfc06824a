# The documentation site: `mkdocs build --strict` (scripts/check) or `mkdocs serve`.
# The Python API is read by griffe from the sources and from the stub python/singid/_singid.pyi
# (static analysis: nothing is imported, so no build of the extension is needed).
site_name: singid
site_description: >-
  Kinematic singularity identification for serial robot arms: where a manipulator is
  singular, which kind, and which way it can move out
repo_url: https://github.com/singid/singid
docs_dir: docs
site_dir: target/site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - Worked examples: examples.md
  - Gallery: gallery.md
  - Theory: THEORY.md
  - Python API:
      - Robots and analysis: api/robot.md
      - Servo and simulation: api/servo.md
      - Dask: api/dask.md
      - Slices (singid map): api/slices.md
      - Errors: api/errors.md
  - Rust API (docs.rs): https://docs.rs/singid

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: [.]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            allow_inspection: false
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_symbol_type_heading: true
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            merge_init_into_class: true
            filters: ["!^_"]
