"""The worked example, clients/python/examples/paper_surge_figure.py, against the real
server: it submits the F14 pair, waits, and writes the paper's five-row surge figure as a
PNG. The PNG is kept in the build's test-artifacts/python folder to look at."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import unittest
from pathlib import Path

import matplotlib.image
import numpy as np

from server_process import ServerProcess, artifacts_dir

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "paper_surge_figure.py"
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
