"""``python -m hslds``: the same command line as the ``hslds`` console script."""

from .cli import main

if __name__ == "__main__":
    main(prog_name="hslds")
