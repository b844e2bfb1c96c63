"""mssfem: calibrated mass-spring systems checked against deal.II finite elements.

Build a Problem (mesh, material, named sets, loads), list the registered models, solve any of
them, compute the converged FEM reference and the per-node errors, or run any study exactly as
the command line does::

    import mssfem
    p = mssfem.Problem.box([0, 0, 0], [0.4, 0.1, 0.1], [8, 2, 2])
    p.set_material(E=1000.0, nu=0.3, rho=0.0125)
    p.add_faces_on_plane("clamped_end", axis=0, value=0.0)
    p.fix("clamped_end")
    p.set_gravity([0, -9.81, 0])
    u, info = mssfem.solve("baudet", p)

Units are SI. Bad input raises ValueError with the C++ message; a solver failure raises
mssfem.SolverError (a RuntimeError).
"""
import atexit as _atexit

from ._mssfem import (  # noqa: F401
    Model,
    Problem,
    SolverError,
    Study,
    build_model,
    commit,
    finite_strain_reference,
    models,
    modes,
    node_errors,
    read_hex_mesh,
    reference,
    reference_modes,
    simulate,
    solve,
    study,
    transient,
)
from . import _mssfem

_mpi = _mssfem._initialize_mpi()


@_atexit.register
def _finalize():
    global _mpi
    _mpi = None


def model_names():
    """The registered model names, in the studies' order."""
    return [m["name"] for m in models()]


def tangent(model, x):
    """The tangent K = -df/dx of a built Model at flat positions x, as scipy.sparse.csc_matrix
    (requires scipy; use Model._tangent_csc for the raw (data, indices, indptr, shape))."""
    import scipy.sparse

    data, indices, indptr, shape = model._tangent_csc(x)
    return scipy.sparse.csc_matrix((data, indices, indptr), shape=shape)


def run(*args):
    """Runs the mssfem command line with these arguments (e.g. run("cantilever", "--model",
    "baudet", "--out", "results")): the same code, files and numbers as the executable.
    Returns the exit status; raises RuntimeError on a non-zero one unless check=False."""
    return _mssfem._run([str(a) for a in args])


def run_study(study, out, check=True, **options):
    """Runs a study as `mssfem <study> --out OUT --<option> <value> ...` would. Options use
    Python names (no_node_files=True -> --no-node-files; model=["baudet", "mss-mc"] ->
    --model baudet,mss-mc). Raises RuntimeError if the command fails and check is true."""
    args = [study, "--out", str(out)]
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if value is True:
            args.append(flag)
        elif value is False or value is None:
            continue
        elif isinstance(value, (list, tuple)):
            args += [flag, ",".join(str(v) for v in value)]
        else:
            args += [flag, str(value)]
    status = run(*args)
    if check and status != 0:
        raise RuntimeError("mssfem " + " ".join(args) + f" failed with status {status}")
    return status
