# The documentation site: `make docs` builds it into site/ (mkdocs build --strict: a broken link or a page
# missing from the nav fails the build).  docs/report/ is written by `make reproduce`; docs/sweeps/ holds
# example grids.  Neither is edited by hand.
site_name: taperarm
site_description: Dynamics of planar serial manipulators (two links or N) with flexible joints and tapered flexible links
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences

validation:
  omitted_files: warn
  not_found: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - User guide:
      - Install: guide/install.md
      - "Modal analysis: modal, map, converge": guide/modal.md
      - "Arms of N links": guide/n-link.md
      - "Transient analysis: simulate, table": guide/transient.md
      - "Optimal profiles: optimize": guide/optimize.md
      - "Measured data: identify, calibrate, compare": guide/measured.md
      - "The study: reproduce, sweep, bench": guide/study.md
      - Python API: guide/api.md
      - File formats: guide/formats.md
      - Identification, calibration from records, export: identify.md
      - The measured-data loop: measured-data-loop.md
      - Limits and errors: limits-and-errors.md
  - Theory:
      - The arm model and the element: theory/model.md
      - Transient analysis and time schemes: theory/transient.md
      - Optimal motion profiles: theory/optimal.md
      - Model updating: theory/calibration.md
      - "The --thesis switch: quirks and evidence": theory/thesis.md
  - Validation:
      - What the report shows: validation.md
      - The report (generated): report/report.md
  - Performance: performance.md
  - Development: development.md
