"""``python -m rovo``: the command line."""

from .cli import main

main()
