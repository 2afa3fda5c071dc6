# The PLOC Lab site. Build: `make docs-build` (figures from real traces, then mkdocs build --strict);
# build and serve on 127.0.0.1: `make docs`; or open site/index.html from disk (offline plugin). Offline by design: no web fonts, no CDN scripts; the
# tests (tests/test_docs.py) load every page in Chromium and fail on any request that leaves 127.0.0.1.
site_name: PLOC Lab
site_description: Learn, debug and use PLOC, Parallel Locally-Ordered Clustering for BVH construction
docs_dir: docs
site_dir: site
strict: true
use_directory_urls: false   # pages as NAME.html, so links work from file:// (no server)

exclude_docs: |
  tools/
  build.mk

watch:
  - lessons
  - reference
  - viz
  - gpu

hooks:
  - docs/tools/hooks.py

extra:
  # The offline plugin's WebWorker shim for file://, vendored (docs/javascripts/): the plugin would
  # otherwise add a script from a CDN, and the site must work with no network.
  polyfills:
    - javascripts/iframe-worker-shim.js

extra_css:
  - stylesheets/extra.css
  - stylesheets/lessons.css

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

theme:
  name: material
  font: false                 # no Google Fonts: the system's fonts, nothing fetched
  language: en
  palette:
    - media: "(prefers-color-scheme: light)"
      scheme: default
      primary: indigo
      accent: teal
  features:
    - navigation.indexes
    - navigation.sections
    - navigation.footer
    - navigation.top
    - content.code.copy
    - toc.follow

plugins:
  - search
  - offline                   # search and navigation from file://: the site works opened from disk
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [build/docs-api]   # ploc/ as links to the folders (docs/tools/hooks.py: link_packages)
          options:
            extensions:
              - docs/tools/griffe_layout.py:PlainTextLayout
            docstring_style: null
            show_source: false
            show_root_heading: true
            show_signature_annotations: true
            separate_signature: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - footnotes
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      pygments_lang_class: true
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true
      dedent_subsections: true
  - pymdownx.tabbed:
      alternate_style: true

nav:
  - Home: index.md
  - Quick start: quickstart.md
  - Lessons:
      - lessons/index.md
      - lessons/01_bvh_and_sah.md
      - lessons/02_agglomerative_clustering.md
      - lessons/03_morton_and_search.md
      - lessons/04_the_ploc_loop.md
      - lessons/05_subtree_collapsing.md
      - lessons/06_gpu_versions.md
      - lessons/07_robustness_and_ties.md
      - lessons/08_traces_and_debugging.md
      - lessons/09_rays_and_the_sah.md
      - lessons/10_history.md
      - lessons/11_gpu_exercise.md
      - lessons/12_capstone.md
  - Design:
      - "The design: contracts, and why": design.md
      - "Architecture: layers, vocabulary, Config": architecture.md
      - Executions and their equivalence: executions.md
      - Trace format: trace-format.md
      - Debug your own PLOC: debug-your-own-ploc.md
      - Numerical robustness: robustness.md
      - How we know it is right: how-we-know.md
      - "Input limits and the file boundary": limits.md
  - Reference:
      - Command line: reference/cli.md
      - "Python API: ploc.reference": reference/api-reference.md
      - "Python API: ploc.lessons": reference/api-lessons.md
      - "Python API: ploc.viz": reference/api-viz.md
  - Benchmarks:
      - Overview: benchmarks.md
      - Native CPU build: benchmarks-native.md
      - GL build: benchmarks-gl.md
      - Stress, memory and the plan: benchmarks-stress.md
  - Contributing: contributing.md
