"""Compiled loops are cached on disk, reused by the next process, and never depend on order.

Each test runs fresh Python processes with their own ``NUMBA_CACHE_DIR``, so what one process
compiled is what the next one finds.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

HEAVY = ("control", "matplotlib", "scipy.signal", "optuna", "dask", "pyarrow", "gymnasium")

# Simulates the named controllers in order (a 0.2 s single run from a tilt), saves the last
# one's states and prints the entry point's cache statistics.
RUN = textwrap.dedent(
    """
    import json, sys
    import numpy as np
    import quadtrack as qt
    from quadtrack.controllers import make
    from quadtrack.engine import kernel
    x0 = np.zeros(12)
    x0[[0, 2, 6]] = 0.3, -0.2, 1.0
    for name in sys.argv[2:]:
        r = qt.simulate(make(name), initial_state=x0, duration=0.2)
    np.save(sys.argv[1], r.state)
    print(json.dumps(kernel.cache_statistics()))
    """
)


def _run(
    cache: Path, out: Path, *controllers: str, source: Path | None = None
) -> tuple[dict[str, int], str]:
    """Run :data:`RUN` in a fresh process; ``source`` is a folder to import quadtrack from."""
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    if source is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(source), env.get("PYTHONPATH", "")])
    done = subprocess.run(
        [sys.executable, "-c", RUN, str(out), *controllers],
        env=env, capture_output=True, text=True, check=True, timeout=600,
    )  # fmt: skip
    return json.loads(done.stdout.strip().splitlines()[-1]), done.stderr


@pytest.mark.slow
def test_second_process_loads_what_the_first_compiled_and_a_damaged_cache_recompiles(
    tmp_path: Path,
) -> None:
    cache = tmp_path / "cache"
    first, said = _run(cache, tmp_path / "a.npy", "pd")
    assert first == {"hits": 0, "misses": 1}
    # Whole lines, so that loops compiled side by side (reproduce's workers) never share one.
    assert "compiling the pd kernel, once per machine ...\n" in said
    assert re.search(r"^compiled the pd kernel in \d+\.\d s$", said, re.MULTILINE)
    second, said = _run(cache, tmp_path / "b.npy", "pd")
    assert second == {"hits": 1, "misses": 0}
    assert "compiling" not in said
    assert np.array_equal(np.load(tmp_path / "a.npy"), np.load(tmp_path / "b.npy"))
    # Truncate every cached object file of the loop: the run recompiles, with the same bits.
    damaged = [p for p in cache.rglob("*.nbc") if "kernel.loop__" in p.name]
    assert damaged
    for path in damaged:
        path.write_bytes(path.read_bytes()[:100])
    third, said = _run(cache, tmp_path / "c.npy", "pd")
    assert third["misses"] == 1
    assert "compiling the pd kernel" in said
    assert np.array_equal(np.load(tmp_path / "a.npy"), np.load(tmp_path / "c.npy"))


@pytest.mark.slow
def test_a_copy_of_the_same_sources_elsewhere_loads_what_the_first_compiled(
    tmp_path: Path,
) -> None:
    # numba files a function's cache under its source file's absolute path: an editable and a
    # non-editable install, or a second clone, each compiled everything again.
    import shutil

    import quadtrack

    installed = Path(quadtrack.__file__).parent
    copies = []
    for name in ("one", "two"):
        shutil.copytree(installed, tmp_path / name / "quadtrack",
                        ignore=shutil.ignore_patterns("__pycache__"))  # fmt: skip
        copies.append(tmp_path / name)
    cache = tmp_path / "cache"
    first, _ = _run(cache, tmp_path / "a.npy", "pd", source=copies[0])
    assert first == {"hits": 0, "misses": 1}
    second, said = _run(cache, tmp_path / "b.npy", "pd", source=copies[1])
    assert second == {"hits": 1, "misses": 0}
    assert "compiling" not in said
    assert np.array_equal(np.load(tmp_path / "a.npy"), np.load(tmp_path / "b.npy"))
    # A changed source file is not the same source: the loop's entry point compiles again,
    # even where the file is one the loop only inlines from (numba checks an entry against its
    # own file alone): with NUMBA_CACHE_DIR set, the folder is not named after the sources, and
    # a stale loop would run the old step. (Its own file, kernel.py, is one of the sources the
    # same stamp hashes.)
    step = copies[1] / "quadtrack" / "engine" / "steps.py"
    step.write_text(step.read_text() + "\n# changed\n")
    third, _ = _run(cache, tmp_path / "c.npy", "pd", source=copies[1])
    assert third == {"hits": 0, "misses": 1}


@pytest.mark.slow
def test_two_processes_needing_the_same_loop_compile_it_once(tmp_path: Path) -> None:
    # reproduce's pool and its main process, or test workers, start cold at the same moment:
    # the second waits for the first's compile and loads it instead of compiling it again.
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    pipes = {"stdout": subprocess.PIPE, "stderr": subprocess.PIPE, "text": True}
    command = [sys.executable, "-c", RUN]
    started = [
        subprocess.Popen([*command, str(tmp_path / f"{k}.npy"), "pd"], env=env, **pipes)
        for k in range(2)
    ]
    done = [process.communicate(timeout=600) for process in started]
    assert all(process.returncode == 0 for process in started)
    stats = [json.loads(out.strip().splitlines()[-1]) for out, _ in done]
    assert sorted(s["misses"] for s in stats) == [0, 1]
    assert sum("compiling the pd kernel" in said for _, said in done) == 1
    assert np.array_equal(np.load(tmp_path / "0.npy"), np.load(tmp_path / "1.npy"))


@pytest.mark.slow
def test_results_do_not_depend_on_compile_order(tmp_path: Path) -> None:
    _run(tmp_path / "one", tmp_path / "pd_first.npy", "pd", "smc-bs")
    _run(tmp_path / "two", tmp_path / "smc_first.npy", "smc-bs")
    _run(tmp_path / "two", tmp_path / "smc_again.npy", "pd", "smc-bs")
    a = np.load(tmp_path / "pd_first.npy")
    assert np.array_equal(a, np.load(tmp_path / "smc_first.npy"))
    assert np.array_equal(a, np.load(tmp_path / "smc_again.npy"))


@pytest.mark.parametrize(
    "code",
    [
        "import quadtrack",
        "import quadtrack\nquadtrack.Stepper, quadtrack.simulate",
        "import quadtrack.cli as c\ntry:\n    c.main(['--version'])\nexcept SystemExit:\n    pass",
        "import quadtrack.cli as c\ntry:\n    c.main(['list'])\nexcept SystemExit:\n    pass",
        "import quadtrack.cli as c\ntry:\n    c.main(['show', 'I'])\nexcept SystemExit:\n    pass",
    ],
    ids=["import", "stepper", "--version", "list", "show"],
)
def test_nothing_heavy_is_imported_at_start(code: str) -> None:
    probe = f"{code}\nimport sys, json\nprint(json.dumps(sorted(sys.modules)))"
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    )
    loaded = set(json.loads(done.stdout.strip().splitlines()[-1]))
    # numba too: these commands must start in the time numpy takes to import.
    assert not loaded & {*HEAVY, "numba"}


@pytest.mark.parametrize("line", ["duration = -1.0", "durration = 1.0", "dt = 0.0"])
def test_a_file_refused_in_its_header_imports_no_model_and_no_law(
    line: str, tmp_path: Path
) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(f'name = "x"\n{line}\n', encoding="utf-8")
    probe = (
        "import quadtrack.cli as c, sys, json\n"
        f"code = c.main(['run', {str(path)!r}])\n"
        "print(json.dumps([code, sorted(sys.modules)]))"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    )
    code, loaded = json.loads(done.stdout.strip().splitlines()[-1])
    assert code == 2 and "quadtrack: error:" in done.stderr
    # What builds a scenario (references, wind, vehicles, controllers) waits for a good header.
    model = {"quadtrack.references", "quadtrack.wind", "quadtrack.scenarios.build",
             "quadtrack.scenarios.model", "quadtrack.engine.job"}  # fmt: skip
    laws = {f"quadtrack.controllers.{m}" for m in ("smc_bs", "lqr", "pd", "pid", "geometric")}
    assert not set(loaded) & (model | laws | {*HEAVY, "numba"})


def test_naming_a_controller_imports_its_module_only() -> None:
    probe = (
        "import sys, json\nfrom quadtrack import controllers\n"
        "before = sorted(sys.modules)\nentry = controllers.REGISTRY['pd']\n"
        "names = list(controllers.REGISTRY)\n"
        "print(json.dumps([before, sorted(sys.modules), names, entry.gains.__name__]))"
    )
    done = subprocess.run(
        [sys.executable, "-c", probe], capture_output=True, text=True, check=True, timeout=120
    )
    before, after, names, gains = json.loads(done.stdout.strip().splitlines()[-1])
    assert not [m for m in before if m.startswith("quadtrack.controllers.") and "pd" in m]
    new = {m for m in set(after) - set(before) if m.startswith("quadtrack.controllers.")}
    assert new == {"quadtrack.controllers.pd"} and gains == "PDGains"
    assert names[:3] == ["smc-bs", "lqr", "backstepping"] and "nmpc" in names


def test_cache_folder_is_named_after_version_and_compiled_sources(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from quadtrack import compile_cache

    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", "/cache-root")
    folder = compile_cache.cache_dir()
    assert folder.parent == Path("/cache-root") / "quadtrack"
    assert folder.name.endswith(compile_cache.source_fingerprint())
    monkeypatch.setenv("NUMBA_CACHE_DIR", "/elsewhere")
    assert compile_cache.cache_dir() == Path("/elsewhere")


def _module_file(package: Path, name: str) -> Path | None:
    """The file of module ``name`` (``quadtrack.x.y``) under ``package``, if it is one."""
    relative = Path(*name.split(".")[1:])
    for file in (package / relative.with_suffix(".py"), package / relative / "__init__.py"):
        if file.is_file():
            return file
    return None


def _imported_files(package: Path, module: str) -> set[Path]:
    """The files of the quadtrack modules ``module`` imports at its top level, transitively."""
    import ast

    seen: set[Path] = set()
    todo = [module]
    while todo:
        file = _module_file(package, todo.pop())
        if file is None or file in seen:
            continue
        seen.add(file)
        for node in ast.parse(file.read_text(encoding="utf-8")).body:
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("quadtrack"):
                target = node.module or ""
                for alias in node.names:  # `from quadtrack.x import y`: y may be a module
                    sub = f"{target}.{alias.name}"
                    todo.append(sub if _module_file(package, sub) else target)
    return seen


def test_the_cache_folder_hashes_every_module_the_loop_compiles() -> None:
    # numba checks a cached loop against the file that defines its entry point only: an edit
    # to any module compiled into it must change the folder, or the old loop is loaded.
    from quadtrack import compile_cache

    package = Path(compile_cache.__file__).parent
    covered = set()
    for name in compile_cache.COMPILED_SOURCES:
        path = package / name
        covered |= set(path.rglob("*.py")) if path.is_dir() else {path}
    compiled = _imported_files(package, "quadtrack.engine.kernel")  # the loop's entry point
    compiled |= _imported_files(package, "quadtrack.engine.stepper_loop")  # the stepper's
    # The kernels' package imports the cache (compile_cache, the version) and layout.py the
    # vehicle's dataclass: Python-side modules none of whose code is compiled.
    python_side = {"__init__.py", "compile_cache.py", "_version.py", "params.py", "errors.py",
                   "_validate.py"}  # fmt: skip
    compiled = {f for f in compiled if f.parent != package or f.name not in python_side}
    assert compiled - covered == set()
    assert package / "engine" / "steps.py" in compiled  # the walk follows the loop's imports


def test_a_law_is_named_by_its_code_the_same_in_every_process() -> None:
    # The name keys the loop's cache entry: it must not change between processes (a name that
    # did was why reproduce compiled again every time), and must change with the code.
    probe = (
        "from quadtrack.engine import kernel\n"
        "from quadtrack.kernels.laws import smc_bs\n"
        "refs = [smc_bs.smc_bs_law] * 7\n"  # reference counts differ from the other process
        "print(kernel._identifier(smc_bs.smc_bs_law))"
    )
    names = {
        subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                       check=True, timeout=120).stdout.strip()
        for _ in range(2)
    }  # fmt: skip
    assert len(names) == 1

    from quadtrack.engine import kernel

    def law_a(t, x):  # type: ignore[no-untyped-def]
        return 1.0 * x

    def law_b(t, x):  # type: ignore[no-untyped-def]
        return 2.0 * x

    law_b.__qualname__ = law_a.__qualname__
    assert kernel._identifier(law_a) != kernel._identifier(law_b)


def test_warmup_covers_every_run_of_the_reproduction_sections() -> None:
    from quadtrack import warmup
    from quadtrack.report.reproduce import MISMATCH_CONTROLLERS, MISMATCH_SCENARIOS

    mismatched = {(j.scenario, j.controller) for j in warmup.jobs() if j.mismatch}
    assert mismatched == {(s, c) for s in MISMATCH_SCENARIOS for c in MISMATCH_CONTROLLERS}
    label = next(j for j in warmup.jobs() if j.mismatch).label()
    assert "mismatched rigid body" in label
    from quadtrack.report import mismatch_mpc

    mpc_part = {(j.scenario, j.controller) for j in warmup.jobs() if j.mpc_part}
    assert mpc_part == {(s, c) for s in MISMATCH_SCENARIOS for c in mismatch_mpc.MPC_CONTROLLERS}
    assert "at the MPC's rate" in next(j for j in warmup.jobs() if j.mpc_part).label()


def test_a_compile_message_names_what_makes_its_loop_one_of_its_own() -> None:
    # reproduce's workers compile loops of one law side by side: the message tells them apart.
    import inspect

    import quadtrack as qt
    from quadtrack.controllers import make
    from quadtrack.engine import simulate
    from quadtrack.engine.job import check_job
    from quadtrack.wind import Wind

    arguments = inspect.signature(qt.simulate).parameters.items()
    defaults = {k: p.default for k, p in arguments if k != "controller"}

    def words(**changes: object) -> str:
        job = check_job(make("smc-bs"), **{**defaults, **changes})
        return simulate._kernel_words(job, simulate._prepare(job))

    assert words() == "smc-bs kernel"
    windy = words(plant="rigid-body", control_period=0.01, wind=Wind(steady=(1.0, 0.0, 0.0)))
    assert windy == "smc-bs kernel (rigid-body, sampled, wind)"
