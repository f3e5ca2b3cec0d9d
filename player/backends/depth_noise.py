"""``DepthNoiseModel``: what a Kinect-class depth sensor does to a clean depth image.

Applied in this order to a clean image ``z`` [m] (depth along the optical axis):

1. **Depth edges**: a pixel whose depth differs from a 4-neighbour's by more than
   ``edge_jump`` times its own depth is missing, and so are pixels within ``edge_width``
   of it (mixed and flying pixels at silhouettes are discarded by the sensor).
2. **Grazing incidence**: a pixel whose surface normal makes an angle larger than
   ``max_incidence`` with its ray returns no signal; normals come from the clean image.
3. **Gaussian noise** along the optical axis, growing about quadratically with depth
   (Khoshelham and Elberink 2012 for the Kinect):

   .. math:: \\tilde z = z + \\sigma(z)\\,\\epsilon, \\quad
             \\sigma(z) = \\sigma_0 + k z^2, \\quad \\epsilon \\sim \\mathcal N(0, 1)

4. **Range**: depths outside ``[min_depth, max_depth]`` are missing (NFOV 2x2 binned
   mode of the Azure Kinect: 0.5 .. 5.46 m).
5. **Dropout**: each remaining pixel is missing with probability ``dropout``.

Missing pixels are encoded as ``0.0``, as the Kinect SDKs do (the detector also reads
NaN as missing). The random draws come from one seeded ``numpy`` generator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from player.exceptions import SensorError
from player.perception.camera_intrinsics import CameraIntrinsics

MISSING = 0.0  # [m] value of a pixel without a measurement


@dataclass(frozen=True, slots=True)
class DepthNoiseConfig:
    """Parameters of the depth sensor's imperfections."""

    sigma_base: float = 1.0e-3  # [m] noise standard deviation at zero depth
    sigma_quadratic: float = 1.5e-3  # [1/m] growth of the standard deviation with depth^2
    min_depth: float = 0.5  # [m] closest valid depth
    max_depth: float = 5.5  # [m] farthest valid depth
    edge_jump: float = 0.05  # [-] relative depth jump to a neighbour that marks an edge
    edge_width: int = 1  # [px] missing band on each side of a depth edge
    max_incidence: float = 1.40  # [rad] (80 deg) rays more grazing than this are missing
    dropout: float = 0.0  # [-] probability that a valid pixel is missing anyway

    def __post_init__(self) -> None:
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"DepthNoiseConfig.dropout must lie in [0, 1), got {self.dropout}")
        if not 0.0 < self.min_depth < self.max_depth:
            raise ValueError(
                "DepthNoiseConfig needs 0 < min_depth < max_depth, got "
                f"{self.min_depth} and {self.max_depth}"
            )
        if self.sigma_base < 0.0 or self.sigma_quadratic < 0.0 or self.edge_width < 0:
            raise ValueError(
                "DepthNoiseConfig: sigma_base, sigma_quadratic and edge_width must not be negative"
            )

    def sigma(self, depth: np.ndarray | float) -> np.ndarray | float:
        """Noise standard deviation [m] at depth [m]."""
        return self.sigma_base + self.sigma_quadratic * np.square(depth)


class DepthNoiseModel:
    """Turns clean renders into sensor-like depth images.

    Args:
        intrinsics: the camera the images come from.
        config: the sensor's imperfections.
        seed: seed of the random generator (same seed, same images).
    """

    def __init__(
        self,
        intrinsics: CameraIntrinsics,
        config: DepthNoiseConfig = DepthNoiseConfig(),
        seed: int = 0,
    ) -> None:
        self.intrinsics = intrinsics
        self.config = config
        self.rng = np.random.default_rng(seed)
        self._rays = intrinsics.ray_directions()

    def invalid_mask(self, clean: np.ndarray) -> np.ndarray:
        """Pixels (height, width) the sensor cannot measure whatever the noise draw.

        These are the depth edges and the grazing rays of steps 1 and 2; the result only
        depends on the clean image, so callers drawing many noisy images of one render
        may compute it once and pass it to :meth:`apply`.
        """
        z = self._checked(clean)
        config = self.config
        edge = np.zeros(z.shape, dtype=bool)
        for axis in (0, 1):
            jump = np.abs(np.diff(z, axis=axis)) > config.edge_jump * np.minimum(
                z[:-1] if axis == 0 else z[:, :-1], z[1:] if axis == 0 else z[:, 1:]
            )
            if axis == 0:
                edge[:-1] |= jump
                edge[1:] |= jump
            else:
                edge[:, :-1] |= jump
                edge[:, 1:] |= jump
        if config.edge_width > 1:
            edge = ndimage.binary_dilation(edge, iterations=config.edge_width - 1)
        points = self._rays * z[..., None]
        normal = np.cross(np.gradient(points, axis=1), np.gradient(points, axis=0))
        norms = np.linalg.norm(normal, axis=-1) * np.linalg.norm(self._rays, axis=-1)
        with np.errstate(invalid="ignore", divide="ignore"):
            cos_incidence = np.abs(np.einsum("ijk,ijk->ij", normal, self._rays)) / norms
        grazing = ~(cos_incidence >= np.cos(config.max_incidence))
        return edge | grazing

    def apply(self, clean: np.ndarray, invalid: np.ndarray | None = None) -> np.ndarray:
        """A noisy depth image (height, width) [m] of a clean one, missing pixels 0.

        Args:
            clean: the clean depth image [m], e.g. from :class:`DepthRenderer`.
            invalid: the result of :meth:`invalid_mask` for ``clean``, if already known.

        Raises:
            SensorError: ``clean`` has the wrong shape or non-finite or negative values.
        """
        z = self._checked(clean)
        config = self.config
        invalid = self.invalid_mask(z) if invalid is None else invalid
        noisy = z + config.sigma(z) * self.rng.standard_normal(z.shape)
        missing = invalid | (noisy < config.min_depth) | (noisy > config.max_depth)
        if config.dropout > 0.0:
            missing |= self.rng.random(z.shape) < config.dropout
        noisy[missing] = MISSING
        return noisy.astype(np.float32)

    def _checked(self, clean: np.ndarray) -> np.ndarray:
        z = np.asarray(clean, dtype=float)
        if z.shape != self.intrinsics.shape:
            raise SensorError(
                f"clean depth image has shape {z.shape}, the camera makes {self.intrinsics.shape}"
            )
        if not np.all(np.isfinite(z)) or np.any(z < 0.0):
            raise SensorError("clean depth image holds non-finite or negative depths")
        return z
