# Table of contents (jb-book format): https://jupyterbook.org/en/stable/structure/toc.html
# Only the files listed here are built (only_build_toc_files: true in _config.yml).
format: jb-book
root: book/intro
parts:
  - caption: The model
    numbered: true
    chapters:
      - file: notebooks/01-model
      - file: notebooks/02-validation
      - file: notebooks/03-case-study
  - caption: The estimators
    numbered: true
    chapters:
      - file: notebooks/04-kalman
      - file: notebooks/05-ekf
      - file: notebooks/06-rts
      - file: notebooks/07-ukf
      - file: notebooks/08-comparison
  - caption: Honest filters
    numbered: true
    chapters:
      - file: notebooks/09-monte-carlo
      - file: notebooks/10-bound-and-observability
      - file: notebooks/11-bad-data
  - caption: Beyond the simulator
    numbered: true
    chapters:
      - file: notebooks/12-real-vehicle
  - caption: Appendices
    chapters:
      - file: book/checks
      - file: book/notation
      - file: book/datasheets
      - file: book/math-tools
      - file: book/running
      - file: book/bibliography
