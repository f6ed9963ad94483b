"""The worked examples against the real server: clients/python/examples/paper_surge_figure.py
submits the F14 pair, waits, and writes the paper's five-row surge figure as a PNG (1200 x
1500 pixels, with curves), whose rows plot exactly the stored series of the crest and trough
runs and the decomposition's odd, even sub- and superharmonic surge, themselves the half
difference and half sum of the plotted totals; the notebook paper_surge_figure.ipynb runs every cell in a real Jupyter kernel (nbclient,
ipykernel) and draws the same figure. The PNGs and the executed notebook are kept in the
build's test-artifacts/python folder to look at."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path
from unittest import mock

import matplotlib.figure
import matplotlib.image
import numpy as np

import basintwin

from server_process import ServerProcess, artifacts_dir

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
EXAMPLE = EXAMPLES / "paper_surge_figure.py"
NOTEBOOK = EXAMPLES / "paper_surge_figure.ipynb"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
# A figure of five rows of curves, axes and labels at 150 dpi is well over 50 KB; a blank
# or failed canvas compresses to a few KB.
MIN_PNG_BYTES = 50_000


def run_example(args, timeout_s=900):
    return subprocess.run([sys.executable, str(EXAMPLE), *args], capture_output=True, text=True,
                          timeout=timeout_s, env=os.environ.copy())


class PaperSurgeFigure(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.server = ServerProcess()

    @classmethod
    def tearDownClass(cls):
        cls.server.cleanup()

    def test_writes_the_png(self):
        out = artifacts_dir("example") / "F14_surge.png"
        if out.exists():
            out.unlink()
        result = run_example(["--server", self.server.address, "--out", str(out)])
        self.assertEqual(result.returncode, 0, result.stderr + self.server.log())
        submitted = re.search(r"submitted F14 as pair batch (\d+)", result.stderr)
        self.assertIsNotNone(submitted, result.stderr)
        self.assertIn("succeeded 100%", result.stderr)
        data = out.read_bytes()
        self.assertEqual(data[:8], PNG_SIGNATURE)
        self.assertGreater(len(data), MIN_PNG_BYTES)
        image = matplotlib.image.imread(str(out))
        self.assertEqual(image.shape[:2], (1500, 1200))  # 8 x 10 in at 150 dpi
        # Curves are drawn: a good share of the pixels is not white.
        ink = np.mean(np.min(image[:, :, :3], axis=2) < 0.9)
        self.assertGreater(ink, 0.02)
        self.check_plotted_series(int(submitted.group(1)))

        # A second figure of the same batch by id: no new runs.
        again = artifacts_dir("example") / "F14_surge_by_batch.png"
        result = run_example(["--server", self.server.address, "--batch", submitted.group(1),
                              "--response", "pitch", "--out", str(again)])
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(again.read_bytes()[:8], PNG_SIGNATURE)

        # A group the batch does not have is refused naming the groups it has (a pair: 0).
        missing = artifacts_dir("example") / "F14_surge_group_3.png"
        result = run_example(["--server", self.server.address, "--batch", submitted.group(1),
                              "--group", "3", "--out", str(missing)])
        self.assertEqual(result.returncode, 1, result.stderr)
        self.assertIn(f"--group = 3: batch {submitted.group(1)} has groups 0 to 0",
                      result.stderr)
        self.assertFalse(missing.exists())

    def check_plotted_series(self, batch_id):
        """What the figure plots, row by row, is the stored data: the script's main() runs
        again in this process on the same batch, its figure is kept instead of closed, and
        each curve is compared with the series and the decomposition read independently."""
        sys.path.insert(0, str(EXAMPLES))
        try:
            import paper_surge_figure as example
        finally:
            sys.path.remove(str(EXAMPLES))
        kept = []
        out = artifacts_dir("example") / "F14_surge_inspected.png"
        with mock.patch.object(example.plt, "close", side_effect=kept.append):
            code = example.main(["--server", self.server.address, "--batch", str(batch_id),
                                 "--out", str(out)])
        self.assertEqual(code, 0)
        figures = [f for f in kept if isinstance(f, matplotlib.figure.Figure)]
        self.assertEqual(len(figures), 1, kept)
        figure = figures[0]
        with basintwin.Client(self.server.address) as client:
            decomposition = client.decomposition(batch_id)
            phases = dict(zip(decomposition.phases_deg, decomposition.run_ids))
            crest = client.series(phases[0.0], ["eta.WG9", "surge"])
            trough = client.series(phases[180.0], ["eta.WG9", "surge"])
            parts = client.decomposition_series(batch_id, channels=["surge"])
        import matplotlib.pyplot as plt
        plt.close(figure)

        def curves(axis):  # the plotted series, not the zero line (its label starts with _)
            return [line for line in axis.lines if not line.get_label().startswith("_")]

        expected_rows = [
            [(crest, "eta.WG9"), (trough, "eta.WG9")],
            [(crest, "surge"), (trough, "surge")],
            [(parts, "surge.odd")],
            [(parts, "surge.even_sub")],
            [(parts, "surge.even_super")],
        ]
        axes = figure.get_axes()
        self.assertEqual(len(axes), len(expected_rows))
        for row, (axis, expected) in enumerate(zip(axes, expected_rows)):
            lines = curves(axis)
            self.assertEqual(len(lines), len(expected), f"row {row + 1}")
            for line, (data, channel) in zip(lines, expected):
                np.testing.assert_array_equal(line.get_xdata(), data["time"], f"row {row + 1}")
                np.testing.assert_array_equal(line.get_ydata(), data[channel],
                                              f"row {row + 1}: {channel}")
        # The parts plotted are those of the totals plotted: on the parts' (trimmed) time grid,
        # odd = (crest - trough) / 2 and even_sub + even_super = (crest + trough) / 2.
        at = np.searchsorted(crest["time"], parts["time"])
        self.assertTrue(np.all(at < len(crest["time"])))
        np.testing.assert_allclose(crest["time"][at], parts["time"], rtol=0, atol=1e-9)
        np.testing.assert_array_equal(trough["time"][at], crest["time"][at])
        scale = np.max(np.abs(crest["surge"]))
        self.assertGreater(scale, 0.0)
        odd = 0.5 * (crest["surge"][at] - trough["surge"][at])
        even = 0.5 * (crest["surge"][at] + trough["surge"][at])
        np.testing.assert_allclose(parts["surge.odd"], odd, rtol=0, atol=1e-12 * scale)
        # even_sub is a spectral filter's output and NaN where a record has gaps: compared
        # where it is finite (all of it for a run of the engine).
        split = parts["surge.even_sub"] + parts["surge.even_super"]
        finite = np.isfinite(split)
        self.assertGreater(np.mean(finite), 0.99)
        np.testing.assert_allclose(split[finite], even[finite], rtol=0, atol=1e-12 * scale)

    def test_notebook_runs_every_cell(self):
        import nbclient
        import nbformat

        artifacts = artifacts_dir("example")
        out = artifacts / "F14_surge_notebook.png"
        if out.exists():
            out.unlink()
        scratch = Path(tempfile.mkdtemp(prefix="basintwin-pytest-jupyter-"))
        saved = dict(os.environ)
        # The kernel inherits this environment: the server, where the figure goes, and
        # Jupyter's and IPython's own files out of the home directory.
        os.environ.update({"BASINTWIN_SERVER": self.server.address, "BASINTWIN_FIGURE": str(out),
                           "JUPYTER_RUNTIME_DIR": str(scratch / "runtime"),
                           "IPYTHONDIR": str(scratch / "ipython")})
        try:
            notebook = nbformat.read(NOTEBOOK, as_version=4)
            client = nbclient.NotebookClient(notebook, timeout=900, kernel_name="python3",
                                             resources={"metadata": {"path": str(EXAMPLES)}})
            client.execute()  # raises CellExecutionError naming the cell on any error
        finally:
            os.environ.clear()
            os.environ.update(saved)
        nbformat.write(notebook, artifacts / "paper_surge_figure.executed.ipynb")
        code = [c for c in notebook.cells if c.cell_type == "code"]
        self.assertTrue(all(c.execution_count for c in code))
        text = "".join(o.get("text", "") for c in code for o in c.outputs)
        self.assertRegex(text, r"batch \d+: succeeded after \d+ updates")
        tables = "".join(o.get("data", {}).get("text/plain", "") for c in code for o in c.outputs)
        self.assertIn("even_sub", tables)
        self.assertIn("image/png", code[-1].outputs[0]["data"])
        self.assertEqual(out.read_bytes()[:8], PNG_SIGNATURE)

    def test_unknown_batch_is_one_line_error(self):
        out = artifacts_dir("example") / "never.png"
        result = run_example(["--server", self.server.address, "--batch", "999",
                              "--out", str(out)])
        self.assertEqual(result.returncode, 1)
        self.assertEqual(result.stderr.strip(),
                         "paper_surge_figure: error: no batch with id 999.")
        self.assertFalse(out.exists())


if __name__ == "__main__":
    unittest.main()
