# The checks CI runs (.ci/run), on each commit: `pre-commit install` once, in the
# environment of `pip install -e '.[dev]'` (the hooks use its pinned ruff and mypy,
# so they need no download and agree with CI).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --force-exclude
        language: system
        types_or: [python, pyi, jupyter]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check --force-exclude
        language: system
        types_or: [python, pyi, jupyter]
      - id: mypy
        name: mypy (quad_drake/)
        entry: mypy
        language: system
        pass_filenames: false
        files: ^(quad_drake/.*\.py|pyproject\.toml)$
