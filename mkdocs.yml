# The documentation: `mkdocs build --strict` (tests/test_docs.py builds it with warnings as errors).
site_name: embcore
site_description: Simulation, identification and control of automotive electromechanical brakes
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false

theme:
  name: material
  # No web fonts: the site works offline.
  font: false
  features:
    - navigation.sections
    - content.code.copy

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: false
            show_root_toc_entry: false
            members_order: source
            show_if_no_docstring: false
            show_signature_annotations: true
            merge_init_into_class: true
            docstring_options:
              ignore_init_summary: true

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - How-to guides:
      - Run a simulation and look at it: how-to/run-and-view.md
      - Any calliper: how-to/any-calliper.md
      - Identify a brake: how-to/identify.md
      - Identify from a rig recording: how-to/rig-recordings.md
      - Clamp-force controllers: how-to/controllers.md
      - Explicit MPC and C export: how-to/explicit-mpc.md
      - Judder compensation: how-to/judder.md
      - Drive cycles and fleets: how-to/drive-cycles.md
      - FMU export: how-to/fmu.md
      - Reproductions and notebooks: how-to/reproductions.md
  - Modelling reference:
      - Overview: modelling/index.md
      - Parameters: modelling/parameters.md
      - The EMB plant (Ch. 3): modelling/plant.md
      - Identification (Ch. 4): modelling/identification.md
      - Clamp-force control (Ch. 5): modelling/control.md
      - Judder compensation (Ch. 6-7): modelling/judder.md
      - Readings of the thesis: modelling/readings.md
      - Errata: modelling/errata.md
  - API reference:
      - embcore: api/embcore.md
      - embcore.control: api/control.md
      - embcore.control.mpc: api/mpc.md
      - embcore.ident: api/ident.md
      - embcore.judder: api/judder.md
      - embcore.drive: api/drive.md
      - embcore.io: api/io.md
      - embcore.fmu: api/fmu.md
      - embcore.scenario: api/scenario.md
      - embcore.analysis: api/analysis.md
      - embcore.batch: api/batch.md
      - embcore.sim: api/sim.md
      - embcore.validation: api/validation.md
      - embcore._core: api/core.md
  - Development: development.md
