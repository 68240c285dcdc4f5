# pre-commit runs the checks ./dev test runs first, with the tools of .venv (pinned by
# requirements.lock), so a commit is checked exactly as CI checks it and nothing is downloaded.
# Once: ./dev check  (makes .venv)  then  .venv/bin/pre-commit install
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types_or: [python, pyi]
      - id: mypy
        name: mypy (sim strict; app, worker)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^(sim/|app/|worker/|pyproject\.toml$)
