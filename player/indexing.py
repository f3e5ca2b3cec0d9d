"""Index helpers for the hot loop."""

from __future__ import annotations

import numpy as np


def as_slice(indices: np.ndarray) -> slice | np.ndarray:
    """A slice for consecutive indices (indexing then gives a view, no copy), else the
    index array."""
    indices = np.asarray(indices)
    if indices.size and np.all(np.diff(indices) == 1):
        return slice(int(indices[0]), int(indices[-1]) + 1)
    return indices
