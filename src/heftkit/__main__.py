"""``python -m heftkit``: the same command line as the ``heftkit`` console script."""

from heftkit.cli import main

raise SystemExit(main())
