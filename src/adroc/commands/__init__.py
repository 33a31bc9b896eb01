"""Sub-commands of the ``adroc`` CLI, one module each, each with ``register(subparsers)``."""
