"""Checkpoints, adaptation and segmentation from Python, each against the CLI on the same input
and checkpoint: the same labels, the same adapted weights, the same messages."""
import json
import os
import threading
import time
import unittest

import numpy as np

import fixture
import pointmaml


class Segment(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.ckpt = fixture.checkpoint()
        cls.model = pointmaml.load_checkpoint(cls.ckpt)
        cls.room = fixture.room()
        cls.stem = os.path.splitext(os.path.basename(cls.room))[0]

    def cli_labels(self, out, *flags):
        fixture.cli("segment", "--model", self.ckpt, "--input", self.room, "--out", out, "--no-render", *flags)
        with open(fixture.path(f"{out}/{self.stem}.summary.json")) as f:
            summary = json.load(f)
        return np.load(fixture.path(f"{out}/{self.stem}.labels.npy")), summary

    def test_checkpoint_fields(self):
        m = self.model
        self.assertEqual(m.kind, "maml")
        self.assertEqual(len(m.class_names), 3)  # background + 2 ways (tiny-test: 2-way)
        self.assertEqual(m.features["points"], 128)
        self.assertEqual(m.arch["classes"], 3)
        params = m.params
        self.assertTrue(all(a.dtype == np.float32 for a in params.values()))
        self.assertEqual(params[list(params)[-1]].shape[0], 3)  # the head's bias: one per class
        recipe = pointmaml.adaptation_recipe(m)
        self.assertEqual(recipe["optimizer"], "sgd")
        self.assertIn("validated", recipe["source"])

    def test_segment_equals_the_cli(self):
        want, summary = self.cli_labels("seg_plain")
        got = pointmaml.segment(self.room, self.model)
        self.assertEqual(got.label.dtype, np.int32)
        np.testing.assert_array_equal(got.label, want)
        self.assertEqual(got.predicted + got.filled, len(want))
        self.assertEqual(got.predicted, summary["predicted"])
        self.assertEqual(got.classes, summary["classes"])
        self.assertAlmostEqual(got.metrics["miou"], summary["metrics"]["miou"], places=9)
        # The same from an in-memory cloud, and from the segmenter alone (head outputs).
        cloud = pointmaml.read_cloud(self.room)
        np.testing.assert_array_equal(pointmaml.segment(cloud, self.model).label, want)
        alone = pointmaml.segment_room(cloud, self.model)
        np.testing.assert_array_equal(alone.head_label, got.head_label)
        self.assertTrue(np.all((alone.confidence > 0) & (alone.confidence <= 1)))

    def test_segment_with_support_equals_the_cli(self):
        want, summary = self.cli_labels("seg_support", "--support", self.room, "--shots", "2", "--steps", "2")
        got = pointmaml.segment(self.room, self.model, support=self.room, shots=2, steps=2)
        np.testing.assert_array_equal(got.label, want)
        self.assertGreater(got.support_points_not_scored, 0)
        self.assertEqual(got.support_points_not_scored, summary["support_points_not_scored"])
        self.assertEqual(got.scored_points, summary["scored_points"])
        self.assertEqual(got.head_classes, summary["head_classes"])
        # The support is the scan itself: the descriptor head is fused (auto), in both the same.
        self.assertGreater(got.head_weight, 0)
        self.assertEqual(got.head_weight, summary["head_weight"])
        want_net, _ = self.cli_labels("seg_support_net", "--support", self.room, "--shots", "2", "--steps", "2",
                                      "--head-weight", "0")
        got_net = pointmaml.segment(self.room, self.model, support=self.room, shots=2, steps=2, head_weight=0)
        np.testing.assert_array_equal(got_net.label, want_net)
        self.assertEqual(got_net.head_weight, 0)
        # With the label-shift correction (off by default in both), the same again.
        want_on, _ = self.cli_labels("seg_support_on", "--support", self.room, "--shots", "2", "--steps", "2",
                                     "--label-shift", "on")
        got_on = pointmaml.segment(self.room, self.model, support=self.room, shots=2, steps=2, label_shift=True)
        np.testing.assert_array_equal(got_on.label, want_on)

    def test_a_text_support_of_codes_reads_through_its_class_map(self):
        # The scan's own points as a text file of codes (x y z r g b code, Oakland-like): read with
        # support_format / support_label_column / support_class_map it is the same support as the scan.
        cloud = pointmaml.read_cloud(self.room)
        want = pointmaml.segment(self.room, self.model, support=self.room, shots=2, steps=2)
        names = want.classes  # S3DIS's 13: the room's labels index them
        text, classes = fixture.path("codes.support"), fixture.path("codes.classes")
        with open(text, "w") as f:
            for (x, y, z), (r, g, b), l in zip(cloud.xyz, cloud.rgb, cloud.label):
                f.write(f"{x:.9g} {y:.9g} {z:.9g} {r} {g} {b} {1000 + l}\n")  # float32 to the bit
        with open(classes, "w") as f:
            f.write("classes " + " ".join(names) + "\n" + "".join(f"{1000 + i} {n}\n" for i, n in enumerate(names)))
        got = pointmaml.segment(self.room, self.model, support=text, shots=2, steps=2, support_format="text",
                                support_label_column=6, support_class_map=classes)
        self.assertEqual(got.head_classes, want.head_classes)
        np.testing.assert_array_equal(got.label, want.label)
        with self.assertRaisesRegex(pointmaml.Error, "codes.support"):
            pointmaml.segment(self.room, self.model, support=text, shots=2, steps=2)  # its extension says nothing
        # adapt and load_support read it the same way: the room's own blocks, the same adapted weights.
        how = dict(support_format="text", support_label_column=6, support_class_map=classes)
        blocks = pointmaml.load_support(text, self.model, shots=2, **how)
        np.testing.assert_array_equal(blocks.data, pointmaml.load_support(self.room, self.model, shots=2).data)
        adapted = pointmaml.adapt(self.model, text, shots=2, steps=2, **how)
        for name, w in pointmaml.adapt(self.model, self.room, shots=2, steps=2).params.items():
            np.testing.assert_array_equal(adapted.params[name], w, err_msg=name)
        with self.assertRaisesRegex(pointmaml.Error, "codes.support"):
            pointmaml.load_support(text, self.model, shots=2)

    def test_a_tilted_scan_is_levelled_as_the_cli_levels_it(self):
        # The room in a camera's frame (turned 50 degrees about x): `segment` and pointmaml.segment
        # level it (up="auto"), the support of its own points with it, and label it the same.
        room = pointmaml.read_cloud(self.room)
        a = np.radians(50)
        xyz = room.xyz.astype(np.float64)
        y, z = xyz[:, 1].copy(), xyz[:, 2].copy()
        xyz[:, 1], xyz[:, 2] = np.cos(a) * y - np.sin(a) * z, np.sin(a) * y + np.cos(a) * z
        tilted = fixture.path("tilted_room.ply")
        pointmaml.write_cloud(tilted, pointmaml.Cloud(xyz.astype(np.float32), rgb=room.rgb, label=room.label,
                                                      class_names=room.class_names))
        fixture.cli("segment", "--model", self.ckpt, "--input", tilted, "--support", tilted, "--shots", "2", "--steps",
                    "2", "--out", "seg_tilted", "--no-render")
        with open(fixture.path("seg_tilted/tilted_room.summary.json")) as f:
            summary = json.load(f)
        self.assertTrue(summary["levelling"]["rotated"], summary["levelling"])
        got = pointmaml.segment(tilted, self.model, support=tilted, shots=2, steps=2)
        np.testing.assert_array_equal(got.label, np.load(fixture.path("seg_tilted/tilted_room.labels.npy")))
        self.assertEqual(got.support_points_not_scored, summary["support_points_not_scored"])
        # In the file's frame (up="z") the blocks are cut on a slant: other labels.
        kept = pointmaml.segment(tilted, self.model, support=tilted, shots=2, steps=2, up="z")
        self.assertFalse(np.array_equal(kept.label, got.label))

    def test_adapt_equals_the_cli(self):
        out = fixture.path("adapted_cli.ckpt")
        fixture.cli("adapt", "--model", self.ckpt, "--support", self.room, "--shots", "2", "--steps", "2", "--out", out)
        want = pointmaml.load_checkpoint(out)
        got = pointmaml.adapt(self.model, self.room, shots=2, steps=2)
        self.assertEqual(got.kind, "adapted")
        self.assertEqual(got.class_names, want.class_names)
        for name, w in want.params.items():
            np.testing.assert_array_equal(got.params[name], w, err_msg=name)
        # The same through the parts: load_support, then adapt_to_site with the recipe's 2 steps.
        support = pointmaml.load_support(self.room, self.model, shots=2)
        self.assertEqual(support.data.shape, (2, 128, 9))
        recipe = pointmaml.adaptation_recipe(self.model)
        recipe["steps"] = 2
        parts = pointmaml.adapt_to_site(self.model, support, recipe)
        for name, w in want.params.items():
            np.testing.assert_array_equal(parts.params[name], w, err_msg=name)
        p = fixture.path("adapted_py.ckpt")
        got.save(p)
        self.assertEqual(pointmaml.load_checkpoint(p).class_names, want.class_names)

    def test_errors_carry_the_clis_message(self):
        bad = fixture.path("bad.ckpt")
        with open(bad, "wb") as f:
            f.write(b"PMCKPT01 truncated")
        with self.assertRaises(pointmaml.Error) as e:
            pointmaml.load_checkpoint(bad)
        rc, out = fixture.cli("segment", "--model", bad, "--input", self.room, "--out", "seg_bad", check=False)
        self.assertNotEqual(rc, 0)
        self.assertIn(str(e.exception), out)
        with self.assertRaises(pointmaml.Error) as e:
            pointmaml.segment(self.room, self.model, support=self.room, steps="many")
        self.assertIn("expected a count", str(e.exception))
        with self.assertRaises(pointmaml.Error) as e:
            pointmaml.segment(self.room, self.model, scratch=True)
        self.assertIn("expected --support", str(e.exception))

    def test_long_calls_release_the_gil(self):
        done = threading.Event()
        result = {}

        def work():
            result["s"] = pointmaml.segment(self.room, self.model, stride=0.25)
            done.set()

        th = threading.Thread(target=work)
        spins = 0
        start = time.perf_counter()
        th.start()
        while not done.is_set():
            spins += 1  # runs only while the segmenter does not hold the GIL
        th.join()
        elapsed = time.perf_counter() - start
        self.assertGreater(elapsed, 0.05)
        self.assertGreater(spins, 10000, f"{spins} spins in {elapsed:.2f} s: the GIL was held")
        self.assertEqual(len(result["s"].label), len(pointmaml.read_cloud(self.room)))


if __name__ == "__main__":
    unittest.main()
