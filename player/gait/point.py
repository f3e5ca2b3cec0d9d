"""``Point``: a planar or spatial position [m] given as a numpy array or a tuple."""

import numpy as np

Point = np.ndarray | tuple[float, ...]
