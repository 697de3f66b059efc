"""Run OpenSim's InverseDynamicsTool; a script run in its own process (see osim_id).

    python _osim_run.py MODEL.osim COORDINATES.mot EXTERNAL_LOADS.xml T0 T1 RESULTS_DIR

OpenSim's wheel bundles its own CasADi (for Moco); it cannot load into a process that
has imported the casadi package, so this file imports nothing of deliversim (and runs
with -P: its folder holds an opensim.py of ours).
"""

import sys

import opensim as osim


def main(model: str, coords: str, loads: str, t0: str, t1: str, results: str) -> int:
    tool = osim.InverseDynamicsTool()
    tool.setModelFileName(model)
    tool.setCoordinatesFileName(coords)
    tool.setExternalLoadsFileName(loads)
    tool.setLowpassCutoffFrequency(-1.0)
    tool.setStartTime(float(t0))
    tool.setEndTime(float(t1))
    tool.setResultsDir(results)
    tool.setOutputGenForceFileName("inverse_dynamics.sto")
    return 0 if tool.run() else 1


if __name__ == "__main__":
    sys.exit(main(*sys.argv[1:]))
