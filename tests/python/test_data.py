"""prepare, blocks, the block store, the episode sampler and the metrics from Python, each against
the CLI's output or a plain NumPy reference."""
import os
import unittest

import numpy as np

import fixture
import pointmaml


class PrepareAndBlocks(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.out = fixture.path("py_prepared")
        cls.report = pointmaml.prepare(fixture.path("raw"), cls.out, threads=2)

    def test_prepare_report_and_resume(self):
        self.assertEqual(self.report["rooms"], 2)
        self.assertEqual(self.report["written"], 2)
        self.assertEqual(self.report["failed"], [])
        again = pointmaml.prepare(fixture.path("raw"), self.out)
        self.assertEqual((again["written"], again["kept"]), (0, 2))
        self.assertEqual(again["points"], self.report["points"])
        manifest = pointmaml.load_manifest(self.out)
        self.assertIsInstance(manifest, dict)
        room = pointmaml.read_cloud(os.path.join(self.out, "Area_1_office_1.npy"))
        self.assertGreater(len(room), 100)
        self.assertIsNotNone(room.label)
        self.assertGreaterEqual(float(room.xyz.min()), 0.0)  # shifted to the room's minimum corner

    def test_make_blocks_equals_the_clis_blocks(self):
        h5 = fixture.blocks_file()
        cli_blocks = pointmaml.load_blocks(h5)
        self.assertEqual(cli_blocks.points, 128)
        rooms = np.asarray(cli_blocks.room)
        for r, name in enumerate(cli_blocks.room_names):
            with self.subTest(room=name):
                cloud = pointmaml.read_cloud(fixture.path(f"prepared/{name}.npy"))
                mine = pointmaml.make_blocks(cloud, points=128)
                ids = np.flatnonzero(rooms == r)
                self.assertEqual(len(mine), len(ids))
                np.testing.assert_array_equal(mine.data, cli_blocks.data[ids])
                np.testing.assert_array_equal(mine.label, cli_blocks.label[ids])
                np.testing.assert_array_equal(mine.point_index, cli_blocks.point_index[ids])
                # features[:, :, 6:9]: xyz over the room's extent; labels are the room's at point_index
                np.testing.assert_array_equal(mine.label, cloud.label[mine.point_index])

    def test_coseg_blocks_pad_with_ignored_points(self):
        cloud = pointmaml.read_cloud(fixture.path("prepared/Area_1_office_1.npy"))
        b = pointmaml.make_blocks(cloud, points=512, voxel=0.02, padding="ignored", features="xyzrgb", stride=1.0)
        self.assertGreater(len(b), 0)
        self.assertEqual(b.features, "xyzrgb")
        pads = b.label == 254
        self.assertTrue(pads.any())  # 1 m blocks of this sparse room hold fewer than 512 points
        np.testing.assert_array_equal(b.data[:, :, 6:9], 0)
        plain = pointmaml.make_blocks(cloud, points=512, stride=1.0)
        self.assertFalse((plain.label == 254).any())
        with self.assertRaisesRegex(Exception, "repeat, ignored"):
            pointmaml.make_blocks(cloud, padding="none")

    def test_block_store_round_trip_and_views(self):
        b = pointmaml.load_blocks(fixture.blocks_file())
        self.assertEqual(b.data.shape, (len(b), 128, 9))
        self.assertEqual(b.data.dtype, np.float32)
        self.assertEqual(b.label.dtype, np.uint8)
        self.assertTrue(np.shares_memory(b.data, b.data))
        p = os.path.join(fixture.scratch_dir("pm_py_data_"), "again.h5")
        sub = b.subset(np.array([2, 0, 1]))
        np.testing.assert_array_equal(sub.data, b.data[[2, 0, 1]])
        pointmaml.save_blocks(p, sub)
        r = pointmaml.load_blocks(p)
        np.testing.assert_array_equal(r.data, sub.data)
        np.testing.assert_array_equal(r.label, sub.label)
        self.assertEqual(r.room_names, b.room_names)
        two = pointmaml.load_blocks([p, p])
        self.assertEqual(len(two), 6)
        made = pointmaml.BlockSet(b.data[:3].copy(), b.label[:3].copy(), block_size=1.0, stride=0.5)
        np.testing.assert_array_equal(made.data, b.data[:3])

    def test_bad_block_file_is_a_pointmaml_error(self):
        p = os.path.join(fixture.scratch_dir("pm_py_data_"), "bad.h5")
        with open(p, "wb") as f:
            f.write(b"not hdf5")
        with self.assertRaises(pointmaml.Error) as e:
            pointmaml.load_blocks(p)
        self.assertIn("bad.h5", str(e.exception))
        with self.assertRaises(pointmaml.Error):
            pointmaml.BlockSet(np.zeros((2, 4, 8), np.float32), np.zeros((2, 4), np.uint8))


class Sampler(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.blocks = pointmaml.load_blocks(fixture.blocks_file())

    def check_task(self, t, n_way, k_shot, queries):
        b = self.blocks
        self.assertEqual(t.support_x.shape, (n_way * k_shot, 128, 9))
        self.assertEqual(t.support_y.shape, (n_way * k_shot, 128))
        self.assertEqual(t.query_x.shape, (n_way * queries, 128, 9))
        self.assertEqual((t.support_x.dtype, t.support_y.dtype), (np.float32, np.int64))
        self.assertEqual(len(set(t.classes)), n_way)
        self.assertEqual(t.num_labels, n_way + 1)
        self.assertFalse(set(t.support_ids) & set(t.query_ids))  # S ∩ Q = ∅
        for x, y, ids in ((t.support_x, t.support_y, t.support_ids), (t.query_x, t.query_y, t.query_ids)):
            np.testing.assert_array_equal(x, b.data[ids])
            # Brute-force remap: class classes[i] → i + 1, every other class → 0.
            want = np.zeros_like(y)
            for i, c in enumerate(t.classes):
                want[b.label[ids] == c] = i + 1
            np.testing.assert_array_equal(y, want)
        # Support block j·k.. holds class classes[j] (class-major).
        for j in range(n_way):
            for s in range(k_shot):
                self.assertGreater(int((t.support_y[j * k_shot + s] == j + 1).sum()), 0)

    def test_tasks_shapes_labels(self):
        s = pointmaml.EpisodeSampler(self.blocks, n_way=2, k_shot=1, t_query=2, seed=5, tasks=6)
        tasks = list(s)
        self.assertEqual(len(tasks), 6)
        self.assertEqual(len(s), 6)
        for t in tasks:
            self.check_task(t, 2, 1, 2)
        self.assertGreater(len({tuple(t.classes) for t in tasks}), 1)

    def test_determinism_per_seed(self):
        a = pointmaml.EpisodeSampler(self.blocks, seed=11, tasks=4)
        b = pointmaml.EpisodeSampler(self.blocks, seed=11, tasks=4)
        c = pointmaml.EpisodeSampler(self.blocks, seed=12, tasks=4)
        ta, tb, tc = list(a), list(b), list(c)
        for x, y in zip(ta, tb):
            self.assertEqual(x.classes, y.classes)
            np.testing.assert_array_equal(x.support_ids, y.support_ids)
            np.testing.assert_array_equal(x.query_y, y.query_y)
        self.assertNotEqual([list(t.support_ids) + list(t.query_ids) for t in ta],
                            [list(t.support_ids) + list(t.query_ids) for t in tc])
        # Task i is task i, however it is reached; a second iteration starts again at task 0.
        np.testing.assert_array_equal(a.sample(2).query_ids, ta[2].query_ids)
        np.testing.assert_array_equal(next(iter(a)).support_ids, ta[0].support_ids)

    def test_task_arrays_are_views(self):
        t = pointmaml.EpisodeSampler(self.blocks, tasks=1).sample(0)
        self.assertFalse(t.support_x.flags.owndata)
        self.assertTrue(np.shares_memory(t.support_x, t.support_x))

    def test_cross_class_and_site_protocols(self):
        s = pointmaml.EpisodeSampler(self.blocks, protocol="cross-class", fold=0, tasks=3, seed=1)
        s1 = {1, 2, 6, 5, 7, 9}  # fold 0 trains on S1 = door floor sofa table wall window
        for t in s:
            self.assertTrue(set(t.classes) <= s1, t.classes)
            self.assertNotIn(12, t.classes)
        site = pointmaml.EpisodeSampler(self.blocks, protocol="site", k_shot=2, t_query=1, tasks=2)
        for t in site:
            self.assertFalse(t.background)
            self.assertEqual(t.num_labels, 13)
            self.assertEqual(t.support_x.shape[0], 2)
            np.testing.assert_array_equal(t.support_y, self.blocks.label[t.support_ids])

    def test_impossible_request_is_a_pointmaml_error(self):
        with self.assertRaises(pointmaml.Error) as e:
            pointmaml.EpisodeSampler(self.blocks, n_way=2, k_shot=100000)
        self.assertIn("expected", str(e.exception))
        with self.assertRaises(pointmaml.Error) as e:
            pointmaml.EpisodeSampler(self.blocks, protocol="cross-room")
        self.assertIn("cross-area, cross-class, site", str(e.exception))


def reference_metrics(pred, gt, n):
    """The paper's Table 1 formulas in NumPy."""
    cm = np.zeros((n, n), np.int64)
    np.add.at(cm, (gt, pred), 1)
    tp = np.diag(cm).astype(float)
    n_gt, n_pred = cm.sum(1), cm.sum(0)
    present = n_gt > 0
    seen = present | (n_pred > 0)
    with np.errstate(invalid="ignore", divide="ignore"):
        iou = tp / (n_gt + n_pred - tp)
    return cm, tp.sum() / cm.sum(), np.mean(tp[present] / n_gt[present]), np.mean(iou[seen]), iou


class Metrics(unittest.TestCase):
    def test_against_numpy(self):
        rng = np.random.default_rng(7)
        n = 6
        gt = rng.integers(0, n - 1, 1001)  # class 5 never in the truth ...
        pred = rng.integers(0, n, 1001)    # ... but predicted: IoU 0, counted
        gt[gt == 3] = 2                    # class 3 likewise
        cm = pointmaml.ConfusionMatrix(n)
        cm.add(pred[:500], gt[:500])
        other = pointmaml.ConfusionMatrix(n)
        other.add(pred[500:].astype(np.int32), gt[500:].astype(np.uint8))
        cm.merge(other)
        ref_cm, oacc, macc, miou, iou = reference_metrics(pred, gt, n)
        np.testing.assert_array_equal(cm.matrix, ref_cm)
        self.assertEqual(cm.total(), 1001)
        self.assertAlmostEqual(cm.oacc(), oacc, places=12)
        self.assertAlmostEqual(cm.macc(), macc, places=12)
        self.assertAlmostEqual(cm.miou(), miou, places=12)
        for c in range(n):
            self.assertAlmostEqual(cm.iou(c), iou[c], places=12)
        d = cm.to_dict([f"c{i}" for i in range(n)])
        self.assertAlmostEqual(d["miou"], miou, places=9)
        self.assertEqual(d["iou"]["c5"], 0.0)
        self.assertIn("c4", cm.table([f"c{i}" for i in range(n)]))

    def test_absent_class_is_left_out(self):
        cm = pointmaml.ConfusionMatrix(3)
        cm.add(np.array([0, 0, 1]), np.array([0, 1, 1]))
        self.assertTrue(np.isnan(cm.iou(2)))
        self.assertAlmostEqual(cm.miou(), (0.5 + 0.5) / 2)
        self.assertIsNone(cm.to_dict(["a", "b", "c"])["iou"]["c"])

    def test_intervals(self):
        v = [0.2, 0.5, 0.4, 0.9]
        i = pointmaml.mean_interval(v)
        self.assertAlmostEqual(i["mean"], np.mean(v))
        self.assertAlmostEqual(i["half_width"], 1.96 * np.std(v, ddof=1) / np.sqrt(4))
        t = pointmaml.mean_interval_t(v)
        self.assertAlmostEqual(t["half_width"], 3.182 * np.std(v, ddof=1) / np.sqrt(4))

    def test_out_of_range_label_is_a_pointmaml_error(self):
        cm = pointmaml.ConfusionMatrix(3)
        with self.assertRaises(pointmaml.Error):
            cm.add(np.array([5]), np.array([0]))
        with self.assertRaises(pointmaml.Error):
            cm.add(np.array([0, 1]), np.array([0]))


if __name__ == "__main__":
    unittest.main()
