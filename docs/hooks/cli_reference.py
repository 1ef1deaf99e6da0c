"""MkDocs hook: the CLI reference page rendered from the Typer app at build time.

A page holding the marker ``<!-- rovo-cli-reference -->`` gets, in its place,
``rovo --help`` and ``rovo COMMAND --help`` of every command, as the installed
command line prints them, so the reference cannot drift from the code.
"""

from __future__ import annotations

MARKER = "<!-- rovo-cli-reference -->"


def help_text(command, name: str) -> str:
    """What ``name --help`` prints for the Click ``command``."""
    import click

    with click.Context(command, info_name=name, terminal_width=100, max_content_width=100) as ctx:
        return command.get_help(ctx)


def reference() -> str:
    """Markdown: the app's help, then one section per command with its help."""
    import typer

    from rovo.cli import app

    root = typer.main.get_command(app)
    parts = ["```text", help_text(root, "rovo"), "```", ""]
    for name, command in root.commands.items():
        parts += [f"## rovo {name}", "", "```text", help_text(command, f"rovo {name}"), "```", ""]
    return "\n".join(parts)


def on_page_markdown(markdown: str, page, config, files) -> str:
    """Replace the marker by the reference (mkdocs ``on_page_markdown`` event)."""
    return markdown.replace(MARKER, reference()) if MARKER in markdown else markdown
