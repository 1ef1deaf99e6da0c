"""``rovo models``: every arm of the catalogue (:data:`rovo.models.CATALOGUE`), what it is and what it needs."""

from __future__ import annotations

from rich import box
from rich.table import Table
from rich.text import Text

from rovo.cli.common import app, console


@app.command("models")
def list_models() -> None:
    """List every arm rovo knows by name: --model NAME takes them all, --urdf NAME those with a URDF."""
    from rovo.models import CATALOGUE

    table = Table(title=Text("Arms (--model NAME; --urdf NAME where there is a URDF, which needs rovo[urdf])"),
                  title_justify="left", box=box.SIMPLE_HEAD)
    for heading in ("name", "joints", "model", "URDF", "what it is"):
        table.add_column(heading, justify="right" if heading == "joints" else "left", no_wrap=heading == "name")
    for name, robot in CATALOGUE.items():
        kind = "analytic" if robot.analytic is not None else "URDF"
        urdf = "-" if robot.urdf is None else ("shipped" if robot.source != "example-robot-data" else "example-robot-data")
        table.add_row(name, str(robot.n_dof), kind, urdf, Text(robot.summary))
    console.print(table, highlight=False)
