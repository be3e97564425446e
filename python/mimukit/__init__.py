"""mimukit: offline calibration and smoothing of magnetic-inertial measurement units.

The functions are those of the compiled extension mimukit._mimukit (pybind11); see its
docstring (help(mimukit)) for the data conventions: numpy arrays in SI units, quaternions
[w, x, y, z] as q_earth_imu with the earth frame ENU.
"""
# The interpreter CMake built the extension for (python/CMakeLists.txt fills it in).
_BUILT_FOR = "@Python_EXECUTABLE@ (Python @Python_VERSION@)"

try:
    import numpy as _numpy  # noqa: F401  (the extension's arrays are numpy arrays)
except ImportError as _e:
    raise ImportError(f"mimukit needs numpy in this interpreter (Debian: python3-numpy); it was "
                      f"built for {_BUILT_FOR}") from _e
try:
    from . import _mimukit as _extension  # noqa: F401
except ImportError as _e:
    raise ImportError(f"mimukit's extension does not load in this interpreter; it was built for "
                      f"{_BUILT_FOR}: {_e}") from _e

from ._mimukit import (  # noqa: F401
    Error,
    ImuCheckWarning,
    FILTER_METHODS,
    SCENARIOS,
    __version__,
    align,
    apply_calibration,
    calibrate,
    filter,
    read_broad,
    read_imu,
    read_mocap,
    read_trajectory,
    score,
    simulate,
    smooth,
)
from ._mimukit import __doc__ as _extension_doc

__doc__ = (__doc__ or "") + "\n" + (_extension_doc or "")

# `from mimukit import *` leaves out `filter`, which would shadow the builtin.
__all__ = [
    "Error", "ImuCheckWarning", "FILTER_METHODS", "SCENARIOS", "align", "apply_calibration",
    "calibrate", "read_broad", "read_imu", "read_mocap", "read_trajectory", "score", "simulate",
    "smooth",
]
