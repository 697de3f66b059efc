"""Files for other tools. OpenSim: coordinates and external loads (.mot), ExternalLoads XML.

Public API (deliversim.interop.opensim; Storage files: deliversim.interop.storage):
    write_opensim(out_dir, motion) -> {kind: path}
    write_coordinates_mot(motion, path, names='deliversim' | 'opensim'), write_grf_mot(motion, path)
    read_mot(path) -> (header, labels, data), write_mot(path, name, labels, data, in_degrees)
    OPENSIM_COORDINATES: our DOF -> OpenSim coordinate names, signs, offsets
"""

from deliversim.interop.opensim import (
    OPENSIM_COORDINATES,
    write_coordinates_mot,
    write_external_loads_xml,
    write_grf_mot,
    write_opensim,
)
from deliversim.interop.storage import read_mot, write_mot

__all__ = [
    "OPENSIM_COORDINATES",
    "read_mot",
    "write_coordinates_mot",
    "write_external_loads_xml",
    "write_grf_mot",
    "write_mot",
    "write_opensim",
]
