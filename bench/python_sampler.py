"""A plain-Python N-way K-shot sampler over a pointmaml block file (h5py + NumPy): the paper's
Algorithm 1 as a PyTorch user would write it without pointmaml, for bench/python_bench.py.
The same rules as data/episodes.h with the cross-area protocol: a block counts for class c with
at least max(5% of P, min(100, P/20.48)) points of c; classes with too few blocks are left out;
no block twice in a task; labels remapped to 0 (background) and 1..n."""
import h5py
import numpy as np


class PlainSampler:
    def __init__(self, path, n_way=2, k_shot=1, t_query=1, num_classes=13):
        with h5py.File(path, "r") as f:
            self.data = f["data"][...]    # [B, P, 9] float32
            self.label = f["label"][...]  # [B, P] uint8
        points = self.label.shape[1]
        threshold = max(0.05 * points, max(1, min(100, round(points * 100 / 2048))))
        counts = np.stack([(self.label == c).sum(1) for c in range(num_classes)], 1)  # [B, C]
        self.blocks_of = [np.flatnonzero(counts[:, c] >= threshold) for c in range(num_classes)]
        self.n, self.k, self.q = n_way, k_shot, t_query * k_shot
        self.pool = [c for c in range(num_classes) if len(self.blocks_of[c]) >= self.k + self.q]
        if len(self.pool) < n_way:
            raise ValueError(f"{path}: expected {n_way} classes with {self.k + self.q} blocks, got {len(self.pool)}")

    def sample(self, rng):
        for _ in range(100):
            classes = rng.choice(self.pool, self.n, replace=False)
            taken, support, query = set(), [], []
            for c in classes:
                free = np.array([b for b in self.blocks_of[c] if b not in taken])
                if len(free) < self.k + self.q:
                    break
                pick = rng.choice(free, self.k + self.q, replace=False)
                support.extend(pick[: self.k])
                query.extend(pick[self.k:])
                taken.update(pick.tolist())
            else:
                return self._task(classes, np.array(support), np.array(query))
        raise ValueError("expected a task after 100 draws, got none")

    def _task(self, classes, support, query):
        remap = np.zeros(256, np.int64)
        remap[classes] = np.arange(1, len(classes) + 1)
        return {"classes": classes, "support_x": self.data[support], "support_y": remap[self.label[support]],
                "query_x": self.data[query], "query_y": remap[self.label[query]]}
