"""A last-layer Laplace approximation: how far an image's features lie from the training data's,
as the network's head sees them, for the hybrid controller's uncertainty.

The head is linear, so with a Gaussian likelihood and a Gaussian prior of precision `prior` on
its weights the posterior over them is Gaussian with covariance (ΦᵀΦ + prior·I)⁻¹ (Φ: the training
features with a bias column), the same for every output up to the noise scale. An image's
predictive spread is then proportional to sqrt(φᵀ Σ φ). The noise scale is left out: the
controller compares the value with a threshold set on validation data, so only its order matters.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LastLayerLaplace:
    covariance: np.ndarray  # (d + 1) x (d + 1), the bias last

    def uncertainty(self, features: np.ndarray) -> np.ndarray:
        """sqrt(φᵀ Σ φ) per row of `features` (N x d), or a float for one vector."""
        phi = np.atleast_2d(np.asarray(features, dtype=np.float64))
        phi = np.hstack([phi, np.ones((len(phi), 1))])
        spread = np.sqrt(np.einsum("ni,ij,nj->n", phi, self.covariance, phi))
        return spread if np.ndim(features) == 2 else float(spread[0])


def fit_last_layer_laplace(features: np.ndarray, prior: float = 1.0) -> LastLayerLaplace:
    phi = np.hstack([np.asarray(features, dtype=np.float64), np.ones((len(features), 1))])
    precision = phi.T @ phi + prior * np.eye(phi.shape[1])
    return LastLayerLaplace(np.linalg.inv(precision))
