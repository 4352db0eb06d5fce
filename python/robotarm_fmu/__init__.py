"""robotarm_fmu: the robot-arm project's FMI 2.0 / FMI 3.0 master and parameter study, from Python.

`simulate(...)` runs a system of FMUs (a list of .fmu files and their wiring, or an SSP file) with
the project's Rust master and returns NumPy arrays by variable name; `study(...)` runs a
parameter table with the Rust code of `fmu-build study`, on this machine's cores or, given a
`dask.distributed.Client`, in chunks on the cluster's workers. See docs/STUDIES.md.
"""

import os
import warnings
from pathlib import Path

import numpy as np

from . import _native

__all__ = ["simulate", "study", "paper_loop", "read_table"]


def _text(value) -> str:
    """A binding's value as the master parses it: a float by its shortest round-trip text."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def _pairs(bindings) -> list:
    if bindings is None:
        return []
    items = bindings.items() if hasattr(bindings, "items") else bindings
    return [(str(k), _text(v)) for k, v in items]


def paper_loop(fmu_dir=None, controller: str = "RbfSmc", fmi_version: int = 2):
    """The paper's loop as `simulate` arguments: ({"RobotArm3": path, controller: path},
    connections q, dq -> controller -> tau). `fmu_dir` defaults to the build's folder of the
    FMI `fmi_version` (2 or 3) units: target/fmu or target/fmu3. The FMI 3.0 units name an
    array element as the FMI 2.0 units name their scalar (`RobotArm3.q[1]`)."""
    fmu_dir = Path(_native.fmu_dir(int(fmi_version)) if fmu_dir is None else fmu_dir)
    fmus = {"RobotArm3": str(fmu_dir / "RobotArm3.fmu"), controller: str(fmu_dir / f"{controller}.fmu")}
    connections = []
    for i in (1, 2, 3):
        connections += [(f"RobotArm3.q[{i}]", f"{controller}.q[{i}]"),
                        (f"RobotArm3.dq[{i}]", f"{controller}.dq[{i}]"),
                        (f"{controller}.tau[{i}]", f"RobotArm3.tau[{i}]")]
    return fmus, connections


def simulate(fmus=None, *, ssp=None, connections=(), bindings=None, duration=None, step=None,
             start=0.0, fmi_version=None) -> dict:
    """Runs a system with the project's master and records every output at every communication
    point. The system is `ssp` (an SSP file: its units, wiring, bindings and default
    experiment; `duration`, `step` and `bindings` override it) or `fmus`, a list of .fmu paths
    (each instance named after its file) or a dict instance name -> path, wired by
    `connections` ((from, to) pairs of "instance.variable"). `bindings` maps "instance.variable"
    to a value (a number, a bool, or text such as an enumeration item). The units may be FMI 2.0
    or FMI 3.0, mixed; with `fmi_version` (2 or 3) each must be of that version. An FMI 3.0
    array is wired, bound and returned by element (`q[2]`).

    Returns {"time": array, "instance.variable": array, ...} (float64). A unit may end the
    simulation before the stop time (FMI 2.0 lets it): the arrays end there, with a
    RuntimeWarning naming the unit and the time."""
    if ssp is None:
        if fmus is None:
            raise ValueError("simulate needs fmus (a list or dict of .fmu paths) or ssp")
        items = fmus.items() if hasattr(fmus, "items") else ((Path(p).stem, p) for p in fmus)
        units = [(str(name), os.fspath(path)) for name, path in items]
    else:
        units = []
    columns, data, ended = _native.simulate(
        units, [(str(a), str(b)) for a, b in connections], _pairs(bindings),
        None if ssp is None else os.fspath(ssp), float(start),
        None if duration is None else float(duration), None if step is None else float(step),
        None if fmi_version is None else int(fmi_version))
    if ended is not None:
        warnings.warn(f"{ended}: the arrays end there, before the stop time", RuntimeWarning,
                      stacklevel=2)
    # Column-major: each array is a contiguous, writable view of the one buffer.
    data = np.frombuffer(data, dtype=np.float64).reshape(len(columns) + 1, -1)
    return dict(zip(["time", *columns], data))


def read_table(path):
    """A parameter table from a CSV file (header: "Instance.variable" names, one row per run) as
    (columns, rows of text), read by the Rust code of `fmu-build study --table`; errors name
    the file, the row and its line."""
    return _native.read_table(os.fspath(path))


def _table(table):
    """(source, columns, rows of text) from a dict column -> values, a CSV path, or (columns,
    rows)."""
    if isinstance(table, (str, os.PathLike)):
        return (os.fspath(table), *read_table(table))
    if hasattr(table, "items"):
        columns = [str(c) for c in table]
        values = [list(v) for v in table.values()]
        lengths = {len(v) for v in values}
        if len(lengths) > 1:
            raise ValueError(f"table columns differ in length: "
                             f"{dict(zip(columns, map(len, values)))}")
        rows = [[_text(v[k]) for v in values] for k in range(lengths.pop() if values else 0)]
        return "table", columns, rows
    columns, rows = table
    return "table", [str(c) for c in columns], [[_text(v) for v in row] for row in rows]


def _run_chunk(columns, rows, first_run, base):
    """One chunk of a study (on a Dask worker): the native study's raw result."""
    return _native.study(columns, rows, first_run=first_run, **base)


def _chunk_bounds(n_rows, chunks):
    """Where the `chunks` pieces of a table of `n_rows` rows start and end: sizes falling in
    proportion to chunks, chunks - 1, ..., 1 (Dask hands them out in that order), so that the
    workers stay evenly busy to the end, the last pieces being a run or two long. 1000 runs on 2
    worker threads: 32 chunks from 61 runs (about 1.3 s) down to 2, far above Dask's cost per
    task. Empty pieces are left out (an empty table is one empty piece)."""
    n = max(1, min(chunks, n_rows))
    total = n * (n + 1) // 2
    bounds = [round(n_rows * (k * n - k * (k - 1) // 2) / total) for k in range(n + 1)]
    return sorted(set(bounds)) if n_rows else [0, 0]


def _column(texts):
    """A parameter column: float64 when every value is a number, else the texts."""
    try:
        return np.array([float(t) for t in texts], dtype=np.float64)
    except ValueError:
        return list(texts)


def _trim_threshold():
    return os.environ.get("MALLOC_TRIM_THRESHOLD_")


def _warn_about_trimming(client):
    """Warns when a worker runs with a small MALLOC_TRIM_THRESHOLD_ (the Dask Nanny's default
    of 65536): glibc then returns freed memory to the system at once and maps it again, which
    cost studies here up to 15 % of their time and 10 % more CPU (docs/STUDIES.md section 4)."""
    small = {w: v for w, v in client.run(_trim_threshold).items()
             if v is not None and int(v) < (32 << 20)}
    if small:
        import warnings
        warnings.warn(f"{len(small)} Dask worker(s) run with MALLOC_TRIM_THRESHOLD_="
                      f"{next(iter(small.values()))}: studies may run up to 15 % slower; start them "
                      "with distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_ set to "
                      "None (docs/STUDIES.md section 4)", RuntimeWarning, stacklevel=3)


def study(table, *, controller="rbf", disturbance="general", duration=None, step=None, ssp=None,
          set=None, fmu_dir=None, threads=None, trajectories=None, progress=False, client=None,
          chunks=None, fmi_version=2) -> dict:
    """Runs the base system once per row of `table` with the Rust code of `fmu-build study`.

    The base is the paper loop (`controller` rbf, rbf-plain or fuzzy; `disturbance` none,
    general or large; 20 s at 1 ms unless `duration`, `step`), or the SSP file `ssp`; `set`
    binds values in every run. `table` is a dict "Instance.variable" -> values, a CSV path, or
    (columns, rows). `threads` per process (default: all cores); `fmu_dir` the built units
    (default: the build's target/fmu, or target/fmu3 with `fmi_version` 3: the same runs
    through the FMI 3.0 units, with the same results bit for bit).

    With `client` (a dask.distributed.Client) the rows are split into `chunks` pieces (default:
    16 per worker thread, the first largest, the last a run or two) that the workers run (one thread each unless `threads`), reading the
    units from `fmu_dir`, which must be a path every worker sees; the result is the same, bit
    for bit, as the local study.

    Returns {"run": int array, each table column, "status": "ok"/"refused" array, "reason":
    list, each value column: float64 array (NaN where refused)}."""
    source, columns, rows = _table(table)
    base = dict(source=source, controller=controller, disturbance=disturbance,
                duration=None if duration is None else float(duration),
                step=None if step is None else float(step),
                ssp=None if ssp is None else os.path.abspath(os.fspath(ssp)), set=_pairs(set),
                fmu_dir=None if fmu_dir is None else os.path.abspath(os.fspath(fmu_dir)),
                fmi_version=int(fmi_version),
                trajectories=None if trajectories is None else os.path.abspath(os.fspath(trajectories)))
    if client is None:
        parts = [_native.study(columns, rows, threads=threads, progress=progress, **base)]
    else:
        _warn_about_trimming(client)
        # The whole table is checked here, so that an error names its row in the table.
        _native.study(columns, rows, check_only=True, **base)
        if chunks is None:
            chunks = 16 * max(1, sum(client.nthreads().values()))
        bounds = _chunk_bounds(len(rows), int(chunks))
        base["threads"] = 1 if threads is None else threads
        futures = [client.submit(_run_chunk, columns, rows[a:b], a + 1, base, pure=False)
                   for a, b in zip(bounds, bounds[1:])]
        parts = client.gather(futures)
    value_columns = parts[0][0]
    out = {"run": np.array([r for p in parts for r in p[1]], dtype=np.int64)}
    for c, name in enumerate(columns):
        out[name] = _column([row[c] for row in rows])
    out["status"] = np.array(["ok" if ok else "refused" for p in parts for ok in p[2]])
    out["reason"] = [why for p in parts for why in p[3]]
    values = np.concatenate([np.frombuffer(p[4], dtype=np.float64) for p in parts])
    values = values.reshape(len(rows), len(value_columns))
    for j, name in enumerate(value_columns):
        out[name] = np.ascontiguousarray(values[:, j])
    return out
