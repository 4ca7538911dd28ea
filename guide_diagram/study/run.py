r"""Simulated-participant studies: every (participant, test) trial of a design, in parallel.

``guide-dog study run`` (:func:`run_study`) simulates each trial of the L9 design (Table
I) or of the 27-run full factorial with a simulated participant on the handle and
appends one row per trial to ``DIR/trials.csv`` as soon as the trial finishes (flushed
and fsync'ed, so an interrupted study loses nothing already written). Trials run in
local worker processes (one per core by default) or on a dask.distributed cluster.

Participants and seeds
----------------------
Participant p (1-based, subject id ``S01``, ``S02``, ...) gets the user parameters
:func:`guide_diagram.world.human.sample_participant` draws from
``numpy.random.default_rng([seed, p])``: the same for all of p's tests and independent
of the number of participants, so a study can be extended (``--participants`` raised) on
a rerun. Each trial's own seed (:func:`trial_seed`, from ``(seed, p, test)``) is written
to the scenario's ``seed``, the RANSAC seed ``slope.seed`` and the depth-noise seed
``camera.noise_seed``, so trials differ in their random draws but a rerun repeats them.

Rows
----
:data:`TRIAL_COLUMNS`: the study data columns of DESIGN.md (questionnaire columns empty,
``interaction`` = the trial's mean handle-force norm [N], what the paper measured), the
levels and policies for readability, then the objective extras of the run's summary.
Choices where the brief is silent:

* A trial whose robot fell gets ``fell = true``, an empty ``error`` and an empty
  ``interaction`` (the mean force of a fallen run is not comparable with that of a
  guided one); its other measures are those up to the fall. ``study analyze
  --drop-incomplete`` then leaves that participant out.
* A trial that raised gets its message in ``error`` and empty measures; a worker process
  that died (segfault, ``os._exit``, out of memory) breaks a local process pool, so the
  trials running at that moment are retried one at a time in a separate one-worker pool
  and only the one that kills it again is recorded as crashed. On dask, a task whose
  worker died is rescheduled by the scheduler and recorded when dask gives up
  (``KilledWorker``).
* ``wall_time_s`` is the simulation's wall time (``Simulator.AdvanceTo``, as in
  ``summary.json``); ``trial_time_s`` the whole trial in the worker (building the
  diagram included) and ``trial_cpu_s`` its CPU time (the part of ``trial_time_s`` that
  does not depend on what else the machine runs); ``worker_max_rss_mb`` the worker's
  peak resident memory so far.
* A rerun with the same ``--out`` skips the (subject, test) pairs already in the file,
  failed ones included (delete their rows to retry them). ``DIR/study.json`` keeps the
  settings that change results (design, seed, locomotion, duration); a rerun with other
  settings is refused.

The 27 scenarios of the full design are those of :mod:`guide_diagram.study.scenarios`
with the policy letters of the level combination (:func:`design_scenario`); for the
nine combinations of Table I they are the ``study-test-N`` scenarios themselves.
``study analyze`` reads tests 1–9 only, so it applies to L9 studies;
:func:`analyze_trials` gives the Interaction Friedman tables of either design.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import multiprocessing
import os
import resource
import socket
import time
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from guide_diagram.study.stats import (
    CSV_COLUMNS,
    FACTORS,
    POLICY_LETTERS,
    StudyTest,
    friedman_table,
    full_factorial_design,
    l9_design,
    level_labels,
    level_means,
)

DESIGNS: tuple[str, ...] = ("l9", "full")
LOCOMOTIONS: tuple[str, ...] = ("trot", "ideal")
TRIALS_FILE = "trials.csv"
SETTINGS_FILE = "study.json"
#: Local worker processes are replaced after about this many trials each: a trial leaves
#: about 7 MB behind in its process (measured on ideal study trials: 365 MB after the
#: first trial, +7.1 MB per trial), so a long study would grow each worker without bound.
MAX_TRIALS_PER_WORKER = 40
#: How long to try to reach a dask scheduler before giving up.
DASK_CONNECT_TIMEOUT = "20s"
#: Settings that change the results: a rerun into the same directory must repeat them.
RESULT_SETTINGS: tuple[str, ...] = ("design", "seed", "locomotion", "duration")

LEVEL_COLUMNS: tuple[str, ...] = (
    "label", "path", "stiffness", "damping", "path_name", "stiffness_policy", "damping_policy",
)
OBJECTIVE_COLUMNS: tuple[str, ...] = (
    "max_force", "tracking_error_mean", "tracking_error_max", "time_to_complete",
    "completed", "fell", "stop_time", "resume_time", "simulated_time", "wall_time_s",
    "trial_time_s", "trial_cpu_s", "trial_seed", "worker", "worker_max_rss_mb", "error",
)
#: Column order of ``trials.csv``.
TRIAL_COLUMNS: tuple[str, ...] = (*CSV_COLUMNS, *LEVEL_COLUMNS, *OBJECTIVE_COLUMNS)
#: Summary entries copied to the row as they are (numbers, None -> empty).
_SUMMARY_KEYS: tuple[str, ...] = (
    "max_force", "tracking_error_mean", "tracking_error_max", "time_to_complete",
    "completed", "fell", "stop_time", "resume_time", "simulated_time", "wall_time_s",
)


# ------------------------------------------------------------------ design & trials


def design_tests(design: str) -> tuple[StudyTest, ...]:
    """The tests of ``design``: ``"l9"`` (Table I) or ``"full"`` (27 runs)."""
    if design == "l9":
        return l9_design()
    if design == "full":
        return full_factorial_design()
    raise ValueError(f"design must be one of {DESIGNS} (got {design!r})")


def design_scenario(test: StudyTest, locomotion: str = "trot"):
    """The :class:`~guide_diagram.sim.scenario.Scenario` of a (path, stiffness, damping) level.

    The combinations of Table I give ``study_scenario(N)`` itself; the others take the
    scenario of the L9 test with the same path (path, start pose, terrain, user stop)
    and set the stiffness and damping policy letters of their levels.
    """
    from guide_diagram.study.scenarios import study_scenario

    l9 = l9_design()
    key = (test.path, test.stiffness, test.damping)
    for t in l9:
        if (t.path, t.stiffness, t.damping) == key:
            return study_scenario(t.test, locomotion)
    same_path = next((t for t in l9 if t.path == test.path), None)
    if same_path is None:
        raise ValueError(f"test.path must be 0, 1 or 2 (got {test.path})")
    for name in ("stiffness", "damping"):
        if getattr(test, name) not in (0, 1, 2):
            raise ValueError(f"test.{name} must be 0, 1 or 2 (got {getattr(test, name)})")
    scenario = study_scenario(same_path.test, locomotion)
    return dataclasses.replace(
        scenario,
        name=f"study-{test.label}",
        stiffness_policy=POLICY_LETTERS[test.stiffness],
        damping_policy=POLICY_LETTERS[test.damping],
    )


def subject_id(participant: int) -> str:
    """``S01`` for participant 1 (at least two digits)."""
    return f"S{participant:02d}"


def participant_parameters(seed: int, participant: int) -> dict[str, float]:
    """The user parameters of participant ``participant`` (1-based) of a study seeded ``seed``.

    The fields :data:`~guide_diagram.world.human.PARTICIPANT_RANGES` names, drawn by
    :func:`~guide_diagram.world.human.sample_participant` from ``default_rng([seed, participant])``.
    """
    from guide_diagram.world.human import PARTICIPANT_RANGES, sample_participant

    drawn = sample_participant(np.random.default_rng([seed, participant]))
    return {name: float(getattr(drawn, name)) for name in PARTICIPANT_RANGES}


def trial_seed(seed: int, participant: int, test: int) -> int:
    """A 31-bit seed of trial (participant, test) of a study seeded ``seed``."""
    return int(np.random.SeedSequence([seed, participant, test]).generate_state(1)[0] >> 1)


@dataclass(frozen=True)
class TrialSpec:
    """One trial as plain data (pickles to any worker; the diagram is built there).

    ``human`` holds the participant's parameters (``HumanParams`` field -> value);
    ``duration`` None runs the scenario's own duration (the run ends 2 s after the path
    is completed, or when the robot falls).
    """

    subject: str
    participant: int
    test: int
    path: int
    stiffness: int
    damping: int
    locomotion: str
    duration: float | None
    seed: int
    human: dict[str, float] = field(default_factory=dict)

    @property
    def study_test(self) -> StudyTest:
        return StudyTest(self.test, self.path, self.stiffness, self.damping)


def trial_specs(
    design: str, participants: int, seed: int, locomotion: str, duration: float | None
) -> list[TrialSpec]:
    """Every trial of the study, participant by participant (S01 tests 1.., S02 ...)."""
    tests = design_tests(design)
    specs = []
    for p in range(1, participants + 1):
        human = participant_parameters(seed, p)
        for t in tests:
            specs.append(TrialSpec(
                subject=subject_id(p), participant=p, test=t.test, path=t.path,
                stiffness=t.stiffness, damping=t.damping, locomotion=locomotion,
                duration=duration, seed=trial_seed(seed, p, t.test), human=dict(human),
            ))
    return specs


def trial_scenario(spec: TrialSpec):
    """The scenario of a trial: its design scenario with the participant and the seeds."""
    scenario = design_scenario(spec.study_test, spec.locomotion)
    return dataclasses.replace(
        scenario,
        seed=spec.seed,
        human=dataclasses.replace(scenario.human, **spec.human),
        slope=dataclasses.replace(scenario.slope, seed=spec.seed),
        camera=dataclasses.replace(scenario.camera, noise_seed=spec.seed),
    )


# ------------------------------------------------------------------------- rows


def _level_cells(spec: TrialSpec) -> dict[str, object]:
    t = spec.study_test
    return {
        "subject": spec.subject, "test": spec.test, "label": t.label,
        "path": f"A{t.path}", "stiffness": f"B{t.stiffness}", "damping": f"C{t.damping}",
        "path_name": t.path_name, "stiffness_policy": t.stiffness_policy,
        "damping_policy": t.damping_policy, "trial_seed": spec.seed,
    }


def _worker_cells() -> dict[str, object]:
    # ru_maxrss is in kB on Linux.
    rss_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    return {"worker": f"{socket.gethostname()}:{os.getpid()}", "worker_max_rss_mb": rss_mb}


def _one_line(message: str) -> str:
    return " ".join(message.split())


def failed_row(spec: TrialSpec, error: BaseException | str) -> dict[str, object]:
    """The row of a trial that did not produce a summary (its error in ``error``)."""
    if isinstance(error, BaseException):
        error = f"{type(error).__name__}: {error}"
    return {**_level_cells(spec), "error": _one_line(error) or "unknown error"}


def summary_row(spec: TrialSpec, summary: dict) -> dict[str, object]:
    """The row of a finished run from its ``summary.json`` content."""
    row: dict[str, object] = _level_cells(spec)
    for key in _SUMMARY_KEYS:
        row[key] = summary.get(key)
    row["fell"] = bool(summary.get("fell", False))
    row["interaction"] = None if row["fell"] else summary["interaction"]
    row["error"] = ""
    return row


def run_trial(spec: TrialSpec) -> dict[str, object]:
    """Simulate one trial (in the calling process) and return its row; never raises.

    Any exception of building or running the diagram is recorded in ``error``.
    """
    wall_time_start, cpu_start = time.perf_counter(), time.process_time()
    try:
        from guide_diagram.sim.diagram import run

        _, summary = run(trial_scenario(spec), duration=spec.duration)
        row = summary_row(spec, summary)
    except Exception as e:  # noqa: BLE001 (a trial's failure is data, not a crash)
        row = failed_row(spec, e)
    row["trial_time_s"] = time.perf_counter() - wall_time_start
    row["trial_cpu_s"] = time.process_time() - cpu_start
    row.update(_worker_cells())
    return row


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, float | np.floating):
        return repr(float(value)) if np.isfinite(value) else ""
    return str(value)


def format_row(row: dict[str, object]) -> list[str]:
    """The CSV fields of a row in :data:`TRIAL_COLUMNS` order (missing cells empty)."""
    unknown = set(row) - set(TRIAL_COLUMNS)
    if unknown:
        raise ValueError(f"row has unknown column(s) {sorted(unknown)}")
    return [_cell(row.get(c)) for c in TRIAL_COLUMNS]


# ------------------------------------------------------------------ trials.csv I/O


def read_trials(path: str | Path) -> list[dict[str, str]]:
    """Rows of an existing ``trials.csv`` (a last line cut short by a crash is dropped).

    Raises:
        ValueError: if the header is not :data:`TRIAL_COLUMNS` or a row has the wrong
            number of fields.
    """
    path = Path(path)
    text = path.read_text(encoding="utf-8")
    if text and not text.endswith("\n"):  # interrupted mid-write: drop the partial line
        text = text[: text.rfind("\n") + 1]
        path.write_text(text, encoding="utf-8")
    lines = text.splitlines()
    if not lines:
        return []
    header = next(csv.reader([lines[0]]))
    if tuple(header) != TRIAL_COLUMNS:
        raise ValueError(
            f"{path}: line 1: the columns are not those study run writes "
            f"({','.join(TRIAL_COLUMNS)}); use another --out"
        )
    rows = []
    for number, fields in enumerate(csv.reader(lines[1:]), start=2):
        if not fields:
            continue
        if len(fields) != len(TRIAL_COLUMNS):
            raise ValueError(
                f"{path}: line {number}: {len(fields)} fields, the header has "
                f"{len(TRIAL_COLUMNS)}"
            )
        rows.append(dict(zip(TRIAL_COLUMNS, fields, strict=True)))
    return rows


class TrialWriter:
    """Appends rows to ``trials.csv``, each flushed and fsync'ed before :meth:`write` returns."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        new = not self.path.exists() or self.path.stat().st_size == 0
        self._file = open(self.path, "a", newline="", encoding="utf-8")  # noqa: SIM115
        self._writer = csv.writer(self._file, lineterminator="\n")
        if new:
            self._writer.writerow(TRIAL_COLUMNS)
            self._sync()

    def _sync(self) -> None:
        self._file.flush()
        os.fsync(self._file.fileno())

    def write(self, row: dict[str, object]) -> None:
        self._writer.writerow(format_row(row))
        self._sync()

    def close(self) -> None:
        self._file.close()

    def __enter__(self) -> TrialWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _check_settings(out_dir: Path, settings: dict) -> None:
    """Refuse to mix results of different settings in one directory; write study.json."""
    settings_path = out_dir / SETTINGS_FILE
    trials_path = out_dir / TRIALS_FILE
    if settings_path.exists():
        try:
            old = json.loads(settings_path.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{settings_path}: not valid JSON ({e})") from e
        differ = [k for k in RESULT_SETTINGS if old.get(k) != settings[k]]
        if differ and trials_path.exists() and read_trials(trials_path):
            was = ", ".join(f"{k}={old.get(k)!r}" for k in differ)
            now = ", ".join(f"{k}={settings[k]!r}" for k in differ)
            raise ValueError(
                f"out_dir: {out_dir} holds a study run with {was} ({settings_path}); this "
                f"run asks for {now}. Use another --out, or the same settings to resume"
            )
        settings = {**settings, "participants": max(settings["participants"],
                                                     int(old.get("participants", 0)))}
    elif trials_path.exists() and trials_path.stat().st_size > 0:
        raise ValueError(
            f"out_dir: {trials_path} exists without {SETTINGS_FILE}; it was not written by "
            "study run (or its settings are lost). Use another --out"
        )
    settings_path.write_text(json.dumps(settings, indent=2, sort_keys=True) + "\n")


# ------------------------------------------------------------------------ execution


def _run_local(
    specs: Sequence[TrialSpec], trial_fn: Callable[[TrialSpec], dict], workers: int,
    emit: Callable[[dict], None],
) -> None:
    """Run ``specs`` on ``workers`` spawned processes; isolate trials that kill a worker.

    At most ``workers`` trials run at a time (so a pool that breaks takes only running
    trials with it). After ``MAX_TRIALS_PER_WORKER * workers`` trials a pool is retired
    (it finishes its running trials, then its processes exit) and a fresh one takes the
    next trials; this is done here rather than with ``max_tasks_per_child``, which can
    deadlock on Python 3.11-3.13 (CPython issue gh-115634).
    """
    context = multiprocessing.get_context("spawn")

    def new_pool(n: int) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(max_workers=n, mp_context=context)

    pending = deque(specs)
    suspects: deque[TrialSpec] = deque()  # trials running when a pool broke
    running: dict[Future, tuple[TrialSpec, ProcessPoolExecutor]] = {}
    pool = new_pool(workers)
    pool_trials = 0
    quarantine: ProcessPoolExecutor | None = None  # one worker, one suspect at a time
    pools = [pool]
    try:
        while pending or suspects or running:
            in_flight = sum(1 for _, owner in running.values() if owner is not quarantine)
            while pending and in_flight < workers:
                if pool_trials >= MAX_TRIALS_PER_WORKER * workers:
                    pool.shutdown(wait=False)  # its running trials still finish
                    pool, pool_trials = new_pool(workers), 0
                    pools.append(pool)
                spec = pending.popleft()
                try:
                    running[pool.submit(trial_fn, spec)] = (spec, pool)
                except BrokenProcessPool:
                    # A worker died after the last wait() returned: this spec never ran.
                    # The broken pool's running trials come back from wait() with the
                    # error (and become suspects); new trials go to a fresh pool.
                    pending.appendleft(spec)
                    pool, pool_trials = new_pool(workers), 0
                    pools.append(pool)
                    continue
                pool_trials += 1
                in_flight += 1
            if suspects and not any(owner is quarantine for _, owner in running.values()):
                if quarantine is None:
                    quarantine = new_pool(1)
                    pools.append(quarantine)
                spec = suspects.popleft()
                running[quarantine.submit(trial_fn, spec)] = (spec, quarantine)
            done, _ = wait(running, return_when=FIRST_COMPLETED)
            broken: set[int] = set()
            for future in done:
                spec, owner = running.pop(future)
                try:
                    emit(future.result())
                except BrokenProcessPool as e:
                    if owner is quarantine:
                        emit(failed_row(spec, f"worker process died ({e})"))
                        quarantine = None
                    else:
                        suspects.append(spec)
                    broken.add(id(owner))
                except Exception as e:  # noqa: BLE001 (raised by trial_fn itself)
                    emit(failed_row(spec, e))
            if not broken:
                continue
            for future, (spec, owner) in list(running.items()):
                if id(owner) not in broken:
                    continue
                del running[future]
                if future.done() and not future.cancelled() and future.exception() is None:
                    emit(future.result())
                else:
                    suspects.append(spec)
            if id(pool) in broken:
                pool, pool_trials = new_pool(workers), 0
                pools.append(pool)
    finally:
        for p in pools:
            p.shutdown(wait=False, cancel_futures=True)


def _run_dask(
    specs: Sequence[TrialSpec], trial_fn: Callable[[TrialSpec], dict], address: str,
    emit: Callable[[dict], None],
) -> None:
    """Run ``specs`` on the dask.distributed scheduler at ``address``."""
    from distributed import Client, as_completed

    try:
        client = Client(address, timeout=DASK_CONNECT_TIMEOUT)
    except (OSError, TimeoutError) as e:
        raise ValueError(f"dask_address: cannot connect to {address!r} ({e})") from e
    try:
        futures = {client.submit(trial_fn, spec, pure=False): spec for spec in specs}
        for future in as_completed(futures):
            spec = futures[future]
            try:
                emit(future.result())
            except Exception as e:  # noqa: BLE001 (KilledWorker, or raised by trial_fn)
                emit(failed_row(spec, e))
            future.release()
    finally:
        client.close()


@dataclass(frozen=True)
class StudyRunResult:
    """What :func:`run_study` did: trial counts, files and wall time [s]."""

    trials_csv: Path
    n_trials: int
    skipped: int
    ran: int
    failed: int
    fell: int
    wall_time_s: float


def _validate(
    design: str, participants: int, seed: int, workers: int | None,
    dask_address: str | None, locomotion: str, duration: float | None,
) -> None:
    if design not in DESIGNS:
        raise ValueError(f"design must be one of {DESIGNS} (got {design!r})")
    if isinstance(participants, bool) or not isinstance(participants, int) or participants < 1:
        raise ValueError(f"participants must be an integer >= 1 (got {participants!r})")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"seed must be an integer >= 0 (got {seed!r})")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, int) or workers < 1
    ):
        raise ValueError(f"workers must be an integer >= 1 (got {workers!r})")
    if workers is not None and dask_address is not None:
        raise ValueError("workers and dask_address exclude each other: a dask cluster "
                         "has its own workers")
    if dask_address is not None and not str(dask_address).strip():
        raise ValueError("dask_address must not be empty")
    if locomotion not in LOCOMOTIONS:
        raise ValueError(f"locomotion must be one of {LOCOMOTIONS} (got {locomotion!r})")
    if duration is not None and not (isinstance(duration, int | float) and duration > 0
                                     and np.isfinite(duration)):
        raise ValueError(f"duration must be a number > 0 [s] or None (got {duration!r})")


def run_study(
    out_dir: str | Path,
    design: str = "l9",
    participants: int = 15,
    seed: int = 0,
    workers: int | None = None,
    dask_address: str | None = None,
    locomotion: str = "trot",
    duration: float | None = None,
    progress: bool = True,
    trial_fn: Callable[[TrialSpec], dict] = run_trial,
    on_row: Callable[[dict], None] | None = None,
) -> StudyRunResult:
    """Simulate every (participant, test) trial not yet in ``out_dir/trials.csv``.

    Args:
        out_dir: output directory (created); ``trials.csv`` and ``study.json`` go there.
        design: ``"l9"`` (Table I, 9 tests) or ``"full"`` (27 tests).
        participants: simulated participants S01.. (>= 1).
        seed: study seed (>= 0): participants' parameters and trial seeds come from it.
        workers: local worker processes (default: one per core); not with ``dask_address``.
        dask_address: scheduler address of a dask.distributed cluster to run the trials on.
        locomotion: ``"trot"`` (the walking robot) or ``"ideal"`` (the ideal base).
        duration: simulated seconds per trial (default: the scenario's; a trial ends
            2 s after completing the path).
        progress: show a tqdm progress bar (trials done, time left) on stderr.
        trial_fn: the function a worker runs on a :class:`TrialSpec` (a module-level
            function, so it pickles); :func:`run_trial` unless testing.
        on_row: called in this process with each row right after it is written.

    Raises:
        ValueError: for bad arguments (naming the argument and the rule), a directory
            holding a study made with other settings, or an unreachable dask scheduler.
    """
    _validate(design, participants, seed, workers, dask_address, locomotion, duration)
    duration = None if duration is None else float(duration)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    settings = {"design": design, "seed": seed, "locomotion": locomotion,
                "duration": duration, "participants": participants}
    _check_settings(out, settings)
    trials_path = out / TRIALS_FILE
    done = set()
    if trials_path.exists():
        done = {(r["subject"], int(r["test"])) for r in read_trials(trials_path)}
    specs = trial_specs(design, participants, seed, locomotion, duration)
    todo = [s for s in specs if (s.subject, s.test) not in done]

    from tqdm import tqdm

    counts = {"failed": 0, "fell": 0}
    wall_time_start = time.perf_counter()
    with TrialWriter(trials_path) as writer, tqdm(
        total=len(todo), unit="trial", desc="study", disable=not progress or not todo,
        dynamic_ncols=True,
    ) as bar:

        def emit(row: dict) -> None:
            writer.write(row)
            counts["failed"] += bool(row.get("error"))
            counts["fell"] += bool(row.get("fell"))
            bar.set_postfix(failed=counts["failed"], fell=counts["fell"], refresh=False)
            bar.update(1)
            if on_row is not None:
                on_row(row)

        if todo and dask_address is not None:
            _run_dask(todo, trial_fn, dask_address, emit)
        elif todo:
            n = workers or os.cpu_count() or 1
            _run_local(todo, trial_fn, min(n, len(todo)), emit)
    return StudyRunResult(
        trials_csv=trials_path, n_trials=len(specs), skipped=len(specs) - len(todo),
        ran=len(todo), failed=counts["failed"], fell=counts["fell"],
        wall_time_s=time.perf_counter() - wall_time_start,
    )


# ------------------------------------------------------------------------- analysis


def analyze_trials(
    csv_path: str | Path, design: str | None = None, drop_incomplete: bool = False
) -> dict:
    """Interaction Friedman tables of a ``trials.csv`` of either design.

    Returns ``{"interaction": {factor: friedman entry}, "subjects": [...], "dropped":
    [...]}`` (entries as in ``friedman.json``; the subjects used and those left out).

    The same statistics as :func:`guide_diagram.study.stats.analyze` (each subject's mean over
    the tests at each level, then the Friedman table), with the level structure of
    ``design`` (default: the one in ``study.json`` next to the file), so it also reads
    the 27 tests of the full design. Subjects missing a test or an interaction value
    (failed or fallen trials) raise, or are left out with ``drop_incomplete``.

    Raises:
        ValueError: naming the file, for incomplete subjects (without ``drop_incomplete``),
            tests outside the design, or fewer than 2 complete subjects.
    """
    csv_path = Path(csv_path)
    if design is None:
        settings_path = csv_path.parent / SETTINGS_FILE
        if not settings_path.exists():
            raise ValueError(f"design: not given and {settings_path} does not exist")
        design = json.loads(settings_path.read_text())["design"]
    tests = design_tests(design)
    values: dict[str, dict[int, float]] = {}
    for number, row in enumerate(read_trials(csv_path), start=2):
        test = int(row["test"])
        if not 1 <= test <= len(tests):
            raise ValueError(f"{csv_path}: line {number}: test {test} is not in design {design}")
        cell = row["interaction"]
        values.setdefault(row["subject"], {})[test] = float(cell) if cell else math.nan
    complete, incomplete = [], []
    for subject, by_test in values.items():
        ok = len(by_test) == len(tests) and all(np.isfinite(v) for v in by_test.values())
        (complete if ok else incomplete).append(subject)
    if incomplete and not drop_incomplete:
        raise ValueError(f"{csv_path}: subject(s) {incomplete} lack a test or an interaction "
                         "value (failed or fallen trials); use drop_incomplete")
    if len(complete) < 2:
        raise ValueError(f"{csv_path}: {len(complete)} complete subject(s), the Friedman "
                         "test needs at least 2")
    matrix = np.array([[values[s][t.test] for t in tests] for s in complete])
    return {"interaction": {
        f: friedman_table(level_means(matrix, f, tests)).to_dict(level_labels(f))
        for f in FACTORS
    }, "subjects": complete, "dropped": incomplete}
