"""CI runs the README's test command exactly as the README prints it."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_calls_the_readmes_test_command_as_printed():
    readme = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    commands = [line.strip() for line in readme if line.strip().endswith("&& python3 -m pytest")]
    assert len(commands) == 1, commands  # one test command in the README
    ci = [line.strip() for line in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()]
    assert commands[0] in ci
