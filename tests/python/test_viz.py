"""Pictures from Python: pointmaml.render draws a cloud as `pointmaml render` does (here its error
colours, the legend off: every point wrong is red, every point right is not), load_png reads the PNG back, and bad
input is a pointmaml.Error that says what was expected."""
import os
import unittest

import numpy as np

import fixture
import pointmaml

WRONG = (225, 30, 30)  # viz/palette.h kWrongColor


def two_halves(n=4000, seed=5):
    """A 4 m x 2 m floor, class 0 on its left half and class 1 on its right, grey."""
    rng = np.random.default_rng(seed)
    xyz = np.column_stack([rng.uniform(0, 4, n), rng.uniform(0, 2, n), rng.uniform(0, 0.02, n)]).astype(np.float32)
    rgb = np.full((n, 3), 128, np.uint8)
    label = (xyz[:, 0] > 2).astype(np.int32)
    return pointmaml.Cloud(xyz, rgb, label, name="halves")


def wrong_pixels(png):
    img = pointmaml.load_png(png)
    return int(np.all(img == np.array(WRONG, np.uint8), axis=2).sum())


class Render(unittest.TestCase):
    def setUp(self):
        self.dir = fixture.scratch_dir("pm_py_viz_")
        self.cloud = two_halves()

    def test_error_colours_follow_the_prediction(self):
        right, wrong = os.path.join(self.dir, "right.png"), os.path.join(self.dir, "wrong.png")
        size = pointmaml.render(right, self.cloud, color="error", view="top", pred=self.cloud.label,
                                class_names=["ground", "tree"], width=320, height=200, legend=False)
        self.assertEqual(size, (320, 200))
        pointmaml.render(wrong, self.cloud, color="error", view="top", pred=1 - self.cloud.label,
                         class_names=["ground", "tree"], width=320, height=200, legend=False)
        self.assertEqual(pointmaml.load_png(wrong).shape, (200, 320, 3))
        self.assertEqual(wrong_pixels(right), 0)
        self.assertGreater(wrong_pixels(wrong), 320 * 200 // 10)  # the floor fills most of a top view

    def test_bad_input_says_what_was_expected(self):
        png = os.path.join(self.dir, "bad.png")
        with self.assertRaisesRegex(pointmaml.Error, "needs a prediction per point"):
            pointmaml.render(png, self.cloud, color="pred")
        with self.assertRaisesRegex(pointmaml.Error, r"expected pred of \[4000\] labels"):
            pointmaml.render(png, self.cloud, color="pred", pred=np.zeros(3, np.int32))
        with self.assertRaisesRegex(pointmaml.Error, "oblique"):
            pointmaml.render(png, self.cloud, view="diagonal")
        self.assertFalse(os.path.exists(png))


if __name__ == "__main__":
    unittest.main()
