"""OpenSim's InverseDynamicsTool on the exported model, motion and contact loads.

Needs the optional ``opensim`` package (``pip install -e ".[opensim]"``). The coordinates
go to OpenSim resampled SUBSTEPS times finer than the samples by a degree-9 Hermite
interpolant of (q, qd, qdd, jerk, snap) (jerk and snap by finite differences of qdd), so
the tool's quintic spline (C4) differentiates back the predicted accelerations at the
sample times. A C2 quintic Hermite of (q, qd, qdd) alone jumps in jerk at every sample,
which the tool's spline smooths: 12 % of the hip's peak torque in walking at 20 substeps,
1 % at 400; the C4 interpolant gives 0.04 % at 20. The torques are compared at the
sample times. The tool runs in a child process
(``_osim_run.py``): OpenSim's bundled CasADi clashes with the casadi package.
"""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from scipy.interpolate import BPoly

from deliversim.interop.opensim import write_coordinates_mot
from deliversim.interop.osim_model import write_osim
from deliversim.interop.storage import read_mot
from deliversim.model.skeleton import DOF_NAMES, ROOT_DOFS
from deliversim.motion.motion import Motion

SUBSTEPS = 20  # coordinate rows per sample interval given to OpenSim
PAD_S = 0.1  # s, coordinates extrapolated past each end (the tool's spline is poor at its ends)


def dense_motion(motion: Motion, substeps: int = SUBSTEPS, pad: float = PAD_S) -> Motion:
    """The motion's coordinates on a grid substeps times finer (sample times kept exactly),
    extended by pad (s) at both ends (extrapolated); module docstring."""
    t = motion.time
    h = float(np.min(np.diff(t))) / substeps
    n_pad = int(np.ceil(pad / h))
    fine = np.concatenate([t[0] - h * np.arange(n_pad, 0, -1)]
                          + [np.linspace(a, b, substeps, endpoint=False) for a, b in zip(t[:-1], t[1:], strict=True)]
                          + [t[-1] + h * np.arange(n_pad + 1)])
    jerk = np.gradient(motion.qdd, t, axis=0)
    snap = np.gradient(jerk, t, axis=0)
    q = BPoly.from_derivatives(t, np.stack([motion.q, motion.qd, motion.qdd, jerk, snap], axis=1))(fine)
    n = len(fine)
    idx = np.clip(np.searchsorted(t, fine + 1e-12, side="right") - 1, 0, len(t) - 1)
    zeros = np.zeros((n, 14))
    return dataclasses.replace(motion, time=fine, q=q, qd=zeros, qdd=zeros, tau=zeros,
                               f_contact=np.zeros((n, 12)), box_mass=motion.box_mass[idx], phase=motion.phase[idx])


def _phase(motion: Motion, sl: slice) -> Motion:
    return dataclasses.replace(motion, **{k: getattr(motion, k)[sl] for k in
                                          ("time", "q", "qd", "qdd", "tau", "f_contact", "box_mass", "phase")})


def opensim_inverse_dynamics(motion: Motion, work_dir: str | Path | None = None,
                              substeps: int = SUBSTEPS) -> np.ndarray:
    """(N, 14) generalised forces OpenSim's InverseDynamicsTool finds at the sample times
    (N m; N for global_y, global_z), DOF order. One tool run per phase (the accelerations
    jump where phases join), each with the model and contact loads of its phase."""
    out = np.empty((len(motion.time), len(DOF_NAMES)))
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(work_dir or tmp).resolve()
        for k, name in enumerate(motion.phases):
            sl = motion.phase_slice(name)
            # Times to the microsecond, as trajectory.csv holds them: with the solver's own
            # times (0.0282948601602557 s steps) the tool's torques in the transitions were
            # off by up to 10 % of a joint's peak (cause not found; rounded: 4e-4).
            part = _phase(dataclasses.replace(motion, time=np.round(motion.time, 6)), sl)
            res_dir = work / f"id_{k}_{name}"
            files = write_osim(res_dir, part)
            xml = files["external_loads_contacts"]
            xml.write_text(xml.read_text().replace(f"<datafile>{files['contact_loads'].name}",
                                                   f"<datafile>{files['contact_loads']}"))
            coords = write_coordinates_mot(dense_motion(part, substeps), res_dir / "coordinates_dense.mot")
            args = [str(files["model"]), str(coords), str(xml), repr(float(part.time[0])),
                    repr(float(part.time[-1])), str(res_dir)]
            res = subprocess.run([sys.executable, "-P", str(Path(__file__).with_name("_osim_run.py")), *args],
                                 capture_output=True, text=True)
            if res.returncode != 0:
                raise RuntimeError(f"OpenSim's InverseDynamicsTool failed: {res.stderr.strip()[-500:]}")
            _, labels, data = read_mot(res_dir / "inverse_dynamics.sto")
            rows = [int(np.argmin(np.abs(data[:, 0] - t))) for t in part.time]
            for j, dof in enumerate(DOF_NAMES):
                col = labels.index(f"{dof}_{'force' if j in ROOT_DOFS[:2] else 'moment'}")
                out[sl, j] = data[rows, col]
    return out


def torque_agreement(motion: Motion, tau: np.ndarray) -> dict[str, float]:
    """Per actuated joint, max |tau - motion.tau| over its peak |motion.tau| (tau (N, 14))."""
    out = {}
    for j in range(3, len(DOF_NAMES)):
        peak = float(np.abs(motion.tau[:, j]).max())
        out[DOF_NAMES[j]] = float(np.abs(tau[:, j] - motion.tau[:, j]).max() / max(peak, 1e-9))
    return out
