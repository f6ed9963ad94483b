"""The worked examples against the real server: clients/python/examples/paper_surge_figure.py
submits the F14 pair, waits, and writes the paper's five-row surge figure as a PNG; the
notebook paper_surge_figure.ipynb runs every cell in a real Jupyter kernel (nbclient,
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

import matplotlib.image
import numpy as np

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

        # A second figure of the same batch by id: no new runs.
        again = artifacts_dir("example") / "F14_surge_by_batch.png"
        result = run_example(["--server", self.server.address, "--batch", submitted.group(1),
                              "--response", "pitch", "--out", str(again)])
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(again.read_bytes()[:8], PNG_SIGNATURE)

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
