"""``python -m redundancy_lab``: the same entry point as the ``redundancy-lab`` command."""

from redundancy_lab.app.cli import main

if __name__ == "__main__":
    raise SystemExit(main())
