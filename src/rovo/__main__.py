"""``python -m rovo``: the command line."""

from .cli import app

app()
