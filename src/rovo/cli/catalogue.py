"""``rovo models``: every arm of the catalogue, and what it needs."""

from __future__ import annotations


from rich import box
from rich.table import Table
from rich.text import Text

from rovo.cli.common import (app, console)


@app.command("models")
def list_models() -> None:
    """List the built-in models and the example-robot-data arms (loaded with --urdf, needs rovo[urdf])."""
    from rovo import models
    from rovo.models.urdf.robots import EXAMPLE_ROBOTS, example_robot_data_dir

    table = Table(title="Built-in models (--model NAME)", title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("model", "joints", "description"):
        table.add_column(h, justify="right" if h == "joints" else "left", no_wrap=h == "model")
    for name, factory in models.REGISTRY.items():
        summary = " ".join((factory.__doc__ or "").strip().split("\n\n")[0].replace("``", "").split())
        table.add_row(name, str(factory().n_dof), Text(summary))
    console.print(table, highlight=False)
    try:
        root = example_robot_data_dir()
    except ImportError:
        root = None
    table = Table(title="example-robot-data arms (--urdf PATH, needs rovo[urdf])", title_justify="left", box=box.SIMPLE_HEAD)
    for h in ("arm", "URDF under robots/", "installed"):
        table.add_column(h, no_wrap=True)
    for name, rel in EXAMPLE_ROBOTS.items():
        table.add_row(name, rel, "yes" if root and (root / rel).is_file() else "no")
    console.print(Text(table.title), highlight=False)
    table.title = None
    console.print(table, highlight=False)
    console.print(f"  robots/ is {root}" if root else "  example-robot-data is not installed: pip install 'rovo[urdf]'",
                  highlight=False, markup=False)
    console.print("  The path of an arm: python3 -c \"from rovo.models.urdf import example_robot; print(example_robot('ur5'))\"",
                  highlight=False, markup=False)
