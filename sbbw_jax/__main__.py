"""`python -m sbbw_jax`: the `sbbw` command line (see `sbbw_jax.cli`)."""

from .cli import main

if __name__ == "__main__":
    raise SystemExit(main())
