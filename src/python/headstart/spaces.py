"""Action and observation spaces: gymnasium.spaces when gymnasium is importable, otherwise small
classes with the same fields (n, shape, dtype, low, high) and methods (contains, sample, seed).
Debian 12 packages no gymnasium, so headstart needs neither it nor any other package for this."""

import numpy as np

try:  # pragma: no cover - depends on what is installed
    import gymnasium.spaces as _gym_spaces
except ImportError:  # pragma: no cover
    _gym_spaces = None


class Discrete:
    """Integers 0 .. n-1 (an action index)."""

    def __init__(self, n, seed=None):
        self.n = int(n)
        self.start = 0
        self.shape = ()
        self.dtype = np.dtype(np.int64)
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self, mask=None):
        if mask is None:
            return np.int64(self._rng.integers(self.n))
        allowed = np.flatnonzero(np.asarray(mask, dtype=bool))
        return np.int64(self._rng.choice(allowed)) if len(allowed) else np.int64(0)

    def contains(self, x):
        if isinstance(x, (int, np.integer)) or (isinstance(x, np.ndarray) and x.shape == ()
                                                 and x.dtype.kind in "iu"):
            return 0 <= int(x) < self.n
        return False

    __contains__ = contains

    def __eq__(self, other):
        return isinstance(other, Discrete) and other.n == self.n

    def __repr__(self):
        return f"Discrete({self.n})"


class Box:
    """Real vectors with elementwise bounds (inf where unbounded); NaN is never contained."""

    def __init__(self, low, high, shape=None, dtype=np.float64, seed=None):
        self.dtype = np.dtype(dtype)
        shape = tuple(shape) if shape is not None else np.shape(low)
        self.shape = shape
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), shape).copy()
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        if self.dtype.kind in "iu":  # integers in low .. high, both included (as gymnasium's Box)
            return self._rng.integers(self.low, self.high, endpoint=True).astype(self.dtype)
        low = np.where(np.isfinite(self.low), self.low, -1.0)
        high = np.where(np.isfinite(self.high), self.high, 1.0)
        return self._rng.uniform(low, high).astype(self.dtype)

    def contains(self, x):
        x = np.asarray(x)
        # An integer Box holds no fractions (gymnasium's Box: x must cast to its dtype).
        kinds = "iu" if self.dtype.kind in "iu" else "fiu"
        return (x.shape == self.shape and x.dtype.kind in kinds and bool(np.all(x >= self.low))
                and bool(np.all(x <= self.high)))

    __contains__ = contains

    def __eq__(self, other):
        return (isinstance(other, Box) and other.shape == self.shape
                and np.array_equal(other.low, self.low) and np.array_equal(other.high, self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"


def discrete(n):
    """gymnasium.spaces.Discrete(n) if gymnasium is importable, else Discrete(n)."""
    return _gym_spaces.Discrete(n) if _gym_spaces else Discrete(n)


def box(low, high, dtype=np.float64):
    """gymnasium.spaces.Box(low, high) if gymnasium is importable, else Box(low, high)."""
    low, high = np.asarray(low, dtype=dtype), np.asarray(high, dtype=dtype)
    return _gym_spaces.Box(low, high, dtype=dtype) if _gym_spaces else Box(low, high, dtype=dtype)


def batch(space, n):
    """The space of n stacked samples of `space` (a Discrete or Box from this module or
    gymnasium), as VectorEnv's action_space and observation_space: a Box of shape
    (n,) + space.shape; for a Discrete, int64 bounds start .. start + space.n - 1. (Gymnasium's
    batch_space makes a MultiDiscrete of a Discrete: a Box holds the same arrays and is the one
    kind both implementations here have.)"""
    if hasattr(space, "n"):  # Discrete
        start = int(getattr(space, "start", 0))
        return box(np.full(n, start), np.full(n, start + int(space.n) - 1), dtype=np.int64)
    # Copies, not broadcast views: each world's bounds stay writable and apart.
    return box(np.tile(space.low, (n,) + (1,) * space.low.ndim),
               np.tile(space.high, (n,) + (1,) * space.high.ndim), dtype=space.dtype)
