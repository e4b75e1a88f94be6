# The documentation site: `make docs` builds it into site/ (the `docs` extra). MkDocs with the
# Material theme for the pages in docs/, mkdocstrings' Python handler for the API reference: griffe
# reads docvo's Google-style docstrings from the source, without importing docvo or torch.
site_name: docvo
site_description: Deep Online Correction (DOC/DOC+) of monocular visual odometry, with a rendered synthetic-data testbed
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    - scheme: default

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences

# Every internal link and anchor is checked (a warning, which `strict` makes an error).
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            # "src, tgt: ..." documents two parameters in one line, as napoleon reads it
            docstring_options:
              warn_unknown_params: false
              warn_missing_types: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            show_signature_annotations: true
            merge_init_into_class: true

nav:
  - Home: index.md
  - Install: install.md
  - Commands and API: usage.md
  - Development: development.md
  - Known limits: limits.md
  - Lessons: lessons.md
  - Guarantees: guarantees.md
  - Your own method: your_method.md
  - Networks: networks.md
  - Studies: studies.md
  - Speed: speed.md
  - Conventions: CONVENTIONS.md
  - Interfaces: INTERFACES.md
  - API reference:
      - api/index.md
      - geometry: api/geometry.md
      - correction: api/correction.md
      - metrics: api/metrics.md
      - synthetic: api/synthetic.md
      - data: api/data.md
      - networks: api/networks.md
      - viz: api/viz.md
      - vo: api/vo.md
      - training: api/training.md
      - study: api/study.md
      - testing: api/testing.md
  - Cite: citing.md
