"""Indicator Basis: approximate and transfer step functions (vertex groups) between meshes.

The numerical core of the extension; it needs numpy, scipy and trimesh and
never Blender. The small public API::

    from ib_addon import Shape, IndicatorBasis, Settings, transfer_groups

    source = Shape(vertices, faces)          # or Shape.from_file("body.obj")
    basis = IndicatorBasis.build(source, k=100)
    alpha = basis.encode(weights)            # Batch-OMP, eq. 9
    approx = basis.decode(alpha)
"""

from .correspondence import MapEstimate, estimate_map
from .map_choice import MapChoice
from .skin_weights import SkinOptions
from .surface_transfer import SurfaceOptions
from .errors import InputError
from .indicator_basis import IndicatorBasis
from .metrics import label_accuracy, relative_error
from .settings import Settings
from .shape import Shape
from .spectrum import Spectrum
from .transfer import GroupResult, approximate_groups, transfer_groups

__all__ = [
    "GroupResult",
    "IndicatorBasis",
    "InputError",
    "MapChoice",
    "MapEstimate",
    "Settings",
    "Shape",
    "SkinOptions",
    "Spectrum",
    "SurfaceOptions",
    "approximate_groups",
    "estimate_map",
    "label_accuracy",
    "relative_error",
    "transfer_groups",
]
