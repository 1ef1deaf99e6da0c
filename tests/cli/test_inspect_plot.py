"""rovo inspect --plot: the findings drawn from a bag, stdout kept for the JSON, the format chosen by the suffix."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from rovo.cli import app

rosbags = pytest.importorskip("rosbags")
from rosbags.rosbag2 import StoragePlugin  # noqa: E402
from support.bagfiles import make_log, write_ros2  # noqa: E402

runner = CliRunner()


def test_a_bag_inspected_and_drawn_with_its_torque_residual(tmp_path, one_line_error):
    import matplotlib.image

    log, ns = make_log(rows=1500)
    bag = write_ros2(tmp_path / "run", log, ns, StoragePlugin.SQLITE3)
    res = runner.invoke(app, ["inspect", str(bag), "--model", "puma560-2dof", "--joints", "shoulder,elbow", "--json",
                              "--plot", str(tmp_path / "inspect.png")])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["rows"] == 1500  # stdout is the JSON alone
    assert f"plot: {tmp_path / 'inspect.png'}" in res.stderr and "model torque" in res.stderr
    pixels = matplotlib.image.imread(tmp_path / "inspect.png")[..., :3]
    assert pixels.std() > 0.05 and len(np.unique((pixels.reshape(-1, 3) * 15).round(), axis=0)) >= 5
    res = runner.invoke(app, ["inspect", str(bag), "--plot", str(tmp_path / "inspect.pdf")])
    one_line_error(res, "--plot", ".png, .svg or .html")
    assert not (tmp_path / "inspect.pdf").exists()
