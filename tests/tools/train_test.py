#!/usr/bin/python3
"""tools/train against real `dimkit export-pairs` output: the TIFF reader reads what dimkit
writes (index.csv agrees with it), the dataset check refuses bad folders with a clear message,
and a few training steps export a model that dimkit's loader accepts (skipped without torch).
Run by ctest with DIMKIT set to the dimkit binary."""
import csv
import json
import os
import subprocess
import sys
import tempfile
import unittest

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "tools", "train"))
import tiff  # noqa: E402
import train  # noqa: E402

DIMKIT = os.environ.get("DIMKIT", os.path.join(ROOT, "build", "apps", "dimkit"))


def have_torch():
    try:
        import torch  # noqa: F401
        return True
    except ImportError:
        return False


class TrainTools(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.TemporaryDirectory()
        t = cls.tmp.name
        subprocess.run([DIMKIT, "--quiet", "synth", "--out", f"{t}/scene", "--config",
                        f"{ROOT}/data-samples/tiny.json"], check=True, stdout=subprocess.DEVNULL)
        subprocess.run([DIMKIT, "--quiet", "export-pairs", f"{t}/scene/truth/scene.json", "--gt",
                        f"{t}/scene/truth/depth", "--out", f"{t}/pairs", "--tile", "192", "--max-pairs", "2"],
                       check=True, stdout=subprocess.DEVNULL)
        cls.pairs = f"{t}/pairs"

    @classmethod
    def tearDownClass(cls):
        cls.tmp.cleanup()

    def test_tiff_reader_agrees_with_index(self):
        with open(os.path.join(self.pairs, "index.csv")) as f:
            rows = list(csv.DictReader(f))
        self.assertGreater(len(rows), 0)
        for r in rows:
            d = tiff.read_tiff(os.path.join(self.pairs, r["pair"], r["tile"], "disparity.tif"))
            left = tiff.read_tiff(os.path.join(self.pairs, r["pair"], r["tile"], "left.tif"))
            self.assertEqual(d.dtype, np.float32)
            self.assertEqual(left.dtype, np.uint8)
            self.assertEqual(d.shape, (int(r["height"]), int(r["width"])))
            k = np.isfinite(d)
            self.assertAlmostEqual(k.mean(), float(r["valid_share"]), places=3)
            self.assertAlmostEqual(float(d[k].min()), float(r["min_disparity"]), places=2)
            self.assertAlmostEqual(float(d[k].max()), float(r["max_disparity"]), places=2)
            self.assertGreater(left.std(), 5)  # a real image, not zeros

    def test_bad_folders_are_refused_by_name(self):
        with tempfile.TemporaryDirectory() as empty:
            with self.assertRaisesRegex(train.DatasetError, "no index.csv"):
                train.load_dataset([empty], 64, 64)
        with self.assertRaisesRegex(train.DatasetError, "smaller than the training crop"):
            train.load_dataset([self.pairs], 64, 4096)
        self.assertEqual(train.main([os.path.join(self.pairs, "nowhere"), "--out", "/tmp/never"]), 2)

    @unittest.skipUnless(have_torch(), "Debian's python3-torch is absent: ./scripts/setup --with-python")
    def test_a_few_steps_export_a_loadable_model(self):
        out = os.path.join(self.tmp.name, "model")
        self.assertEqual(train.main([self.pairs, "--out", out, "--feature-steps", "3", "--mlp-steps", "3",
                                     "--batch", "2", "--crop", "32x64", "--tile", "128", "--overlap", "32",
                                     "--edge-negative", "6", "--far-negative", "5,20"]), 0)
        m = json.load(open(os.path.join(out, "model.json")))
        self.assertEqual(m["feature_dim"], 64)
        self.assertTrue(os.path.isfile(os.path.join(out, m["features"])))
        # dimkit's own loader takes it (model.json and ONNX agree) and matches with it.
        with open(os.path.join(self.pairs, "index.csv")) as f:
            r = next(csv.DictReader(f))
        tile = os.path.join(self.pairs, r["pair"], r["tile"])
        lo, hi = int(float(r["min_disparity"])) - 2, int(float(r["max_disparity"])) + 3
        p = subprocess.run([DIMKIT, "--quiet", "stereo", "--left", f"{tile}/left.tif", "--right", f"{tile}/right.tif",
                            "--disparities", f"{lo},{hi}", "--similarity", "cosine", "--model",
                            os.path.join(out, "model.json"), "--levels", "1", "--out", os.path.join(out, "d.tif")],
                           capture_output=True, text=True)
        self.assertEqual(p.returncode, 0, p.stderr)
        self.assertEqual(tiff.read_tiff(os.path.join(out, "d.tif")).shape, (int(r["height"]), int(r["width"])))

    @unittest.skipUnless(have_torch(), "Debian's python3-torch is absent: ./scripts/setup --with-python")
    def test_edge_negatives_take_the_other_surfaces_disparity(self):
        import numpy as np
        import torch
        # Left columns 0-9 at disparity 2, 10-19 at disparity 9: the match column is x - d.
        d = np.where(np.arange(20) < 10, 2.0, 9.0)[None, None, :].repeat(4, 1)
        xr = torch.from_numpy((np.arange(20)[None, None, :] - d).astype(np.float32))
        known = torch.ones(xr.shape, dtype=torch.bool)
        known[0, 0, 15] = False
        n, ok = train.edge_negatives(torch, xr, known, 3, torch.Generator().manual_seed(1))
        x = torch.arange(20).expand_as(xr)
        self.assertTrue(ok.any())
        # A negative is kept only where it is another surface's disparity, and is then that one.
        other = torch.where(x < 10, x - 9.0, x - 2.0)
        self.assertTrue(torch.equal(n[ok], other[ok]))
        self.assertFalse(ok[(x < 7) | (x > 12)].any())  # out of reach of the edge
        self.assertFalse(ok[0, 0, 15])  # its own truth unknown


if __name__ == "__main__":
    unittest.main()
