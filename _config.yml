# Jupyter Book 1 configuration: https://jupyterbook.org/en/stable/customize/config.html
# The build runs with warnings as errors (make book: -W -n --keep-going), so every key
# here must keep the build at zero warnings.

title: State estimation for an autonomous forklift
author: The AGV estimation book contributors
copyright: "2026"
logo: ""

# Build only the pages listed in _toc.yml; everything else in the tree is ignored.
only_build_toc_files: true
# Caches that tools write into the tree (pytest's .pytest_cache holds a README.md) must be
# listed too: a stray page outside the TOC is a warning, and warnings are errors.
exclude_patterns:
  - .venv
  - _build
  - benchmarks
  - tests
  - tools
  - agv
  - docs
  - .ci
  - .git
  - .github
  - .pytest_cache
  - .ruff_cache
  - .jupyter_cache
  - "*.egg-info"
  - "**/.ipynb_checkpoints"
  - "**/__pycache__"
  - README.md
  - LICENSE

# Every notebook is executed on every build, in a fresh kernel, with its own folder as
# the working directory. An exception in any cell fails the build.
execute:
  execute_notebooks: force
  timeout: 600
  allow_errors: false
  raise_on_error: true
  show_tb: true
  stderr_output: show
  run_in_temp: false

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - substitution
  myst_url_schemes: [mailto, http, https]
  myst_dmath_double_inline: true

bibtex_bibfiles:
  - book/references.bib

# The HTML must read with no network at all: no launch buttons, no thebe, no
# comments, no analytics, no repository buttons, MathJax bundled.
html:
  favicon: ""
  use_edit_page_button: false
  use_repository_button: false
  use_issues_button: false
  use_multitoc_numbering: true
  home_page_in_navbar: true
  extra_footer: ""
  baseurl: ""
  analytics:
    google_analytics_id: ""
    plausible_analytics_domain: ""
    plausible_analytics_url: ""
  comments:
    hypothesis: false
    utterances: false
  announcement: ""

launch_buttons:
  notebook_interface: classic
  binderhub_url: ""
  jupyterhub_url: ""
  thebe: false
  colab_url: ""
  deepnote_url: ""

latex:
  latex_engine: xelatex

sphinx:
  extra_extensions:
    - sphinxcontrib.bibtex
    - sphinx-mathjax-offline
    - sphinx_exercise
  # Drops sphinx-thebe's CDN loader from every page (Jupyter Book always loads thebe).
  local_extensions:
    offline_assets: tools/
    # Alt text from the caption where a figure has none, and a link to the full-size image.
    figure_links: tools/
    # No test markers in the code a reader sees, no exponent notation in the prose.
    reader_view: tools/
  config:
    # Notebook execution: fail the build on the first error.
    nb_execution_raise_on_error: true
    nb_execution_show_tb: true
    # Markdown printed by a cell (tables built from the code) is parsed as MyST.
    nb_render_markdown_format: myst
    # Figures: PNG only. If a notebook ever emits SVG as well, prefer the PNG.
    # (myst-nb: a lower number wins; the default puts SVG at 40, PNG at 50.)
    nb_mime_priority_overrides:
      - [html, image/svg+xml, 55]
    # Never load the ipywidgets / require.js bundles from a CDN.
    nb_ipywidgets_js: {}
    # Citations: author-year in the text, a single bibliography page.
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    # Numbered equations and figures, referenced with {eq}`label` and {numref}`label`.
    math_numfig: true
    numfig: true
    html_show_copyright: true
    # Every figure carries its own :alt: text (tools/figure_links.py warns otherwise).
    figure_alt_required: true
    # The book's changes to the theme: contrast and small screens (book/_static/screen.css).
    html_static_path: [book/_static]
    html_css_files: [screen.css]
    # No remote fonts or scripts from the theme.
    html_theme_options:
      search_bar_text: "Search this book..."
      use_download_button: true
      use_fullscreen_button: true
      use_repository_button: false
      use_issues_button: false
      use_edit_page_button: false
      use_source_button: false
      launch_buttons:
        notebook_interface: classic
        binderhub_url: ""
        jupyterhub_url: ""
        thebe: false
        colab_url: ""
        deepnote_url: ""
      show_toc_level: 2
      navigation_with_keys: false
