"""``python -m nsmb`` is the ``nsmb`` console script."""

from nsmb.cli import console_main

if __name__ == "__main__":  # guard: process-based workers (loky, dask) re-import __main__
    raise SystemExit(console_main())
