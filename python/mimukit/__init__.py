"""mimukit: offline calibration and smoothing of magnetic-inertial measurement units.

The functions are those of the compiled extension mimukit._mimukit (pybind11); see its
docstring (help(mimukit)) for the data conventions: numpy arrays in SI units, quaternions
[w, x, y, z] as q_earth_imu with the earth frame ENU.
"""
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
