"""``python -m poregrain.config [docs/config.md]``: refresh the generated blocks of the docs."""

from poregrain.config.docs import main

if __name__ == "__main__":
    raise SystemExit(main())
