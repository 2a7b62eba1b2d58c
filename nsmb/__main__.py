"""``python -m nsmb`` is the ``nsmb`` console script."""

from nsmb.cli import main

raise SystemExit(main())
