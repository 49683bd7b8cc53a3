"""The torch layer (pointmaml.tensors, needs python3-torch): tensors share the arrays' memory, and
the example meta-trains a PyTorch model on pointmaml's sampler."""
import os
import subprocess
import sys
import unittest

import numpy as np

import fixture
import pointmaml

try:
    import torch
    import pointmaml.tensors as pt
except ImportError:
    torch = None


@unittest.skipIf(torch is None, "python3-torch is not installed")
class Tensors(unittest.TestCase):
    def test_tasks_as_tensors_share_memory(self):
        blocks = pointmaml.load_blocks(fixture.blocks_file())
        sampler = pointmaml.EpisodeSampler(blocks, n_way=2, k_shot=1, seed=3, tasks=2)
        for t, d in zip(sampler, pt.tasks(sampler)):
            self.assertEqual(d["support_x"].dtype, torch.float32)
            self.assertEqual(d["support_y"].dtype, torch.int64)
            self.assertEqual(tuple(d["query_x"].shape), t.query_x.shape)
            np.testing.assert_array_equal(d["support_y"].numpy(), t.support_y)
            self.assertEqual(d["classes"], t.classes)
        t = sampler.sample(0)
        d = pt.task(t)
        self.assertEqual(d["support_x"].data_ptr(), t.support_x.ctypes.data)  # no copy
        cloud = pointmaml.read_cloud(fixture.room())
        c = pt.cloud(cloud)
        self.assertEqual(c["xyz"].data_ptr(), cloud.xyz.ctypes.data)
        self.assertEqual(c["label"].dtype, torch.int32)
        b = pt.blocks(blocks)
        self.assertEqual(tuple(b["data"].shape), (len(blocks), 128, 9))

    def test_example_meta_trains(self):
        example = os.path.join(fixture.SOURCE, "examples", "meta_train_torch.py")
        r = subprocess.run([sys.executable, example, "--blocks", fixture.blocks_file(), "--steps", "3",
                            "--meta-batch", "2"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                           timeout=120)
        self.assertEqual(r.returncode, 0, r.stdout)
        self.assertIn("meta-step 3/3: query loss", r.stdout)
        self.assertIn("meta-trained: query mIoU", r.stdout)


if __name__ == "__main__":
    unittest.main()
