"""The mutation check of the certified-loop promise: each bug that would break it (that the
loop a design certifies is the loop that runs, its limits and its file honest), put back into a
copy of the package by a minimal source edit, makes the test suite fail.

A mutation check tests the tests. Each entry of :data:`MUTATIONS` names one bug, the source
edits that put it back (an exact snippet of a module, which must occur exactly once, and its
replacement) and the tests that must catch it. The package under test (the folder of
``suspension.__file__``, its built core included) is copied to a temporary folder, the edits
applied there, and the catching tests run in a child ``python -m pytest -x`` from the
repository with the copy first on ``PYTHONPATH``. The child reports the ``suspension`` it
imported through a small plugin (:data:`PROBE`, its file named by the environment variable
``SUSPENSION_MUTATION_PROBE``, which no conftest sets); the check asserts that it was the copy,
and that the run failed with at least one failed test (exit status 1 and "failed" in pytest's
summary: a collection error or an import error is not a caught mutation). A control runs each
distinct set of catching tests on an unmutated copy, which must pass with none skipped: a
failure under a mutation is then the mutation caught. The children run side by side, one per
core (one at a time in a pytest-xdist worker, where the workers share the cores).

The other half of the check, a gain scaled until its true H-infinity norm exceeds its certified
gamma, is in tests/test_certificates.py ("the mutations").

Bug -> mutation -> catching tests (every test alone catches its mutation; test files under
tests/, the hostile design files of test_design_file_hostile.py by their ids):

fault-tolerant-command-clip
    A fault-tolerant design (Theorems 4.1/4.2) clips its command at u_max, so that a weak mode
    applies only part of the certified force. synthesis/design.py: ``_command_limit`` gives
    u_max for every theorem. test_design.py::test_simulate_runs_the_certified_loop_without_
    repeating_a_setting[Theorem 4.2], test_design.py::test_the_controller_is_the_certified_law
    [Theorem 4.2].
thesis-sliding-surface
    A user's half car gets the thesis's printed sliding surface (6.18). synthesis/sliding.py:
    ``default_surface`` returns ``-thesis.SURFACE_6_18``. test_synthesis_sliding.py::
    test_a_users_half_car_gets_a_surface_of_its_own.
theorem-3-2-no-force-limit
    Theorem 3.2 takes no force limit. synthesis/delay_partitioned.py: ``_force_part`` poses
    nothing. test_force_limits.py::test_the_limit_is_certified_and_handed_to_the_law
    [Theorem 3.2].
fuzzy-no-force-limit
    The fuzzy designs (Corollary 5.2, Theorem 5.2) take no force limit. synthesis/fuzzy.py:
    ``_force_blocks`` poses nothing. test_force_limits.py::test_the_limit_is_certified_and_
    handed_to_the_law[Corollary 5.2].
file-gamma-unchecked
    A design file's edited gamma (1.0, -8.16) loads, and the reproduction's store reuses such
    a planted file. synthesis/design_file.py: gamma is not compared with the sqrt(g) the
    certificate proves. Hostile files 16-state-gamma, 17-state-gamma; test_design_file_
    hostile.py::test_the_store_solves_again_a_planted_file_whose_gamma_was_edited.
json-duplicate-keys
    A design file may give gamma twice. _files.py: ``loads_json`` without its duplicate-key
    hook. test_design_file_hostile.py::test_strict_json_refuses_what_a_design_file_cannot_mean
    [twice]; hostile file 0-state-text.
json-non-finite-constants
    A design file's gamma may be NaN or Infinity. _files.py: ``loads_json`` takes JSON's
    extension constants. test_strict_json_refuses_what_a_design_file_cannot_mean[NaN],
    [Infinity]; hostile file 1-state-text.
json-overflowing-floats
    A design file's gamma may be 1e400 (read as infinity). _files.py: ``loads_json`` takes
    floats that overflow. test_strict_json_refuses_what_a_design_file_cannot_mean[1e400];
    hostile file 4-state-text.
file-norms-unchecked
    A design file's hinf_norm and delayed_hinf_norm load whatever they say. synthesis/
    design_file.py: the stored norms are not compared with the recomputed ones. Hostile files
    24-state-hinf_norm, 30-delay-delayed_hinf_norm.
corollary-3-2-verified-from-certificate
    Corollary 3.2 is verified from the certificate's script variables, not from the controller
    that runs (a file with its law edited loads verified). synthesis/output_feedback.py: the
    certificate keeps script-A, -B, -C and ``_law_variables`` hands them back.
    test_design_file_hostile.py::test_edited_gains_are_refused_even_with_their_own_norms
    [output]; test_design_law.py::test_a_negated_law_is_refused[Corollary 3.2].
theorem-3-2-verified-from-certificate
    Theorem 3.2 is verified from the certificate's Kb, not Kb = K Pb of the gain that runs.
    synthesis/delay_partitioned.py: the certificate keeps Kb and the verifier reads it.
    test_edited_gains_are_refused_even_with_their_own_norms[delay]; test_a_negated_law_is_
    refused[Theorem 3.2].
corollary-5-2-verified-from-certificate
    Corollary 5.2 is verified from the certificate's Y_j, not Y_j = M_a0 K_j Pb of the gains
    that run. synthesis/fuzzy.py: the certificate keeps Y_j and the verifier reads it.
    test_edited_gains_are_refused_even_with_their_own_norms[fuzzy]; test_a_negated_law_is_
    refused[Corollary 5.2].
    (For these three the edited-gains test is the exact one: it recomputes the file's norms for
    the edited law, so that only the verifier can refuse it. The negated-law test catches the
    mutation through its message: the file is then refused for its norms, not its
    inequalities.)
file-refusal-speaks-of-solver
    A file whose certificate does not prove its gains is refused with a message of solver
    margins, though no solver ran. synthesis/design_file.py: ``_check_proof`` raises the
    solve's ``check_verified`` error. test_design_file_hostile.py::test_a_refused_certificate_
    speaks_of_the_file_not_of_a_solver.
export-c-shapes-unchecked
    ``export_c`` writes a 3-state law for a 4-state plant. c_export.py: ``_check_law`` takes
    the sizes from the law, not the plant. test_c_export_hostile.py::test_a_law_that_does_not_
    fit_the_plant_writes_nothing.
export-c-says-clipped
    ``export_c``'s comment says the command is clipped for a law without a force limit.
    c_export.py: ``_limited`` writes a clipping note for every law. test_c_export_hostile.py::
    test_without_a_force_limit_nothing_is_clipped_nor_said_to_be.
cli-design-on-another-car
    ``suspension simulate --vehicle car2.toml --design bus.json`` runs the law on another car
    without a word. cli/simulate.py: ``_certificate`` finds no reason to refuse.
    test_cli_consistency.py::test_a_design_on_another_vehicle_is_refused.
cli-ignores-mass-ranges
    ``design state-feedback`` silently ignores a vehicle file's [mass_ranges]. cli/design.py:
    ``run`` does not refuse the file's unused settings. test_cli_consistency.py::test_mass_
    ranges_a_theorem_cannot_use_are_refused.
applied-force-is-the-command
    A run's applied-force channel is the commanded force (under a 20 s delay nothing is
    applied). results.py: ``u_applied`` read from the core's command. test_force_limit.py::
    test_a_delay_longer_than_the_run_applies_nothing_whatever_is_commanded.
constraints-ok-ignores-clipping
    ``constraints_ok`` is true for a run its law clipped. results.py: ``ConstraintReport`` is
    truthy whatever ``clipped`` says. test_force_limit.py::test_the_report_is_truthy_only_for_
    an_unclipped_run_within_its_limits.
covers-every-road
    Nothing says that a road lies outside the disturbance energy the certificate covers.
    synthesis/design.py: ``covers`` is true for every road. test_design_energy_and_rounding.py::
    test_a_big_bump_lies_outside_what_the_certificate_covers.

Every bug of the list has a code site in the package and a mutation above; none is left to a
"caught by" note alone.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

import suspension

ROOT = Path(__file__).resolve().parents[1]
"""The repository: the child runs its tests from here."""

PACKAGE = Path(suspension.__file__).resolve().parent
"""The package under test, as imported (the source tree or an installed copy), with its core."""

PROBE_ENV = "SUSPENSION_MUTATION_PROBE"
"""The environment variable naming the file the child's probe writes."""

PROBE = '''"""Writes the suspension package the run imported to $SUSPENSION_MUTATION_PROBE."""
import os
import sys


def pytest_sessionfinish(session, exitstatus):
    module = sys.modules.get("suspension")
    with open(os.environ["SUSPENSION_MUTATION_PROBE"], "w", encoding="utf-8") as f:
        f.write("" if module is None else module.__file__)
'''
"""The child's plugin (``-p _mutation_probe``): which ``suspension`` its tests imported."""

CHILD_TIMEOUT = 600.0
"""s: a child run that takes longer is a broken harness, not a caught mutation."""

MAX_CHILDREN = 4
"""Children run side by side, one per core up to this many."""


@dataclass(frozen=True)
class Edit:
    """A source edit: in ``file`` (a path inside the package), ``old`` replaced by ``new``."""

    file: str
    old: str
    new: str


@dataclass(frozen=True)
class Mutation:
    """A bug, the edits that put it back and the tests (node ids relative to the repository)
    that must catch it."""

    name: str
    bug: str
    edits: tuple[Edit, ...]
    tests: tuple[str, ...]


DESIGN = "tests/test_design.py::"
HOSTILE = "tests/test_design_file_hostile.py::"
HOSTILE_FILE = HOSTILE + "test_a_hostile_design_file_is_a_design_file_error_naming_its_field"
EDITED_GAINS = HOSTILE + "test_edited_gains_are_refused_even_with_their_own_norms"
STRICT_JSON = HOSTILE + "test_strict_json_refuses_what_a_design_file_cannot_mean"
NEGATED = "tests/test_design_law.py::test_a_negated_law_is_refused"
LIMITS = "tests/test_force_limits.py::test_the_limit_is_certified_and_handed_to_the_law"

MUTATIONS = (
    Mutation(
        "fault-tolerant-command-clip",
        "a fault-tolerant design clips its command at u_max, not the applied force",
        (
            Edit(
                "synthesis/design.py",
                'return None if self.theorem in MODE_THEOREMS else self.settings.get("u_max")',
                'return self.settings.get("u_max")',
            ),
        ),
        (
            f"{DESIGN}test_simulate_runs_the_certified_loop_without_repeating_a_setting"
            "[Theorem 4.2]",
            f"{DESIGN}test_the_controller_is_the_certified_law[Theorem 4.2]",
        ),
    ),
    Mutation(
        "thesis-sliding-surface",
        "every half car's default sliding surface is the thesis's printed (6.18)",
        (
            Edit(
                "synthesis/sliding.py",
                "    B = np.mean([ss.B for ss in vertex_plants], axis=0)\n",
                "    from .. import thesis\n\n    return -thesis.SURFACE_6_18\n",
            ),
        ),
        ("tests/test_synthesis_sliding.py::test_a_users_half_car_gets_a_surface_of_its_own",),
    ),
    Mutation(
        "theorem-3-2-no-force-limit",
        "Theorem 3.2 takes u_max but poses no force limit",
        (
            Edit(
                "synthesis/delay_partitioned.py",
                "    if u_max is None:\n        return {}\n"
                "    bmat = cp.bmat if xp is cp else np.block\n"
                '    return {"force": ',
                "    return {}\n    bmat = cp.bmat if xp is cp else np.block\n"
                '    return {"force": ',
            ),
        ),
        (f"{LIMITS}[Theorem 3.2]",),
    ),
    Mutation(
        "fuzzy-no-force-limit",
        "the fuzzy designs take u_max but pose no force limit",
        (
            Edit(
                "synthesis/fuzzy.py",
                "    if u_max is None:\n        return {}\n"
                "    bmat = cp.bmat if xp is cp else np.block\n"
                '    return {\n        f"force rule',
                "    return {}\n    bmat = cp.bmat if xp is cp else np.block\n"
                '    return {\n        f"force rule',
            ),
        ),
        (f"{LIMITS}[Corollary 5.2]",),
    ),
    Mutation(
        "file-gamma-unchecked",
        "a design file's gamma is not compared with the sqrt(g) its certificate proves",
        (
            Edit(
                "synthesis/design_file.py", "    if not design.gamma == gamma:\n", "    if False:\n"
            ),
        ),
        (
            f"{HOSTILE_FILE}[16-state-gamma]",
            f"{HOSTILE_FILE}[17-state-gamma]",
            f"{HOSTILE}test_the_store_solves_again_a_planted_file_whose_gamma_was_edited",
        ),
    ),
    Mutation(
        "json-duplicate-keys",
        "a design file may give a field twice (the last one read)",
        (Edit("_files.py", "            object_pairs_hook=_unique_keys,\n", ""),),
        (f"{STRICT_JSON}[twice]", f"{HOSTILE_FILE}[0-state-text]"),
    ),
    Mutation(
        "json-non-finite-constants",
        "a design file may write NaN and Infinity",
        (Edit("_files.py", "            parse_constant=_constant,\n", ""),),
        (f"{STRICT_JSON}[NaN]", f"{STRICT_JSON}[Infinity]", f"{HOSTILE_FILE}[1-state-text]"),
    ),
    Mutation(
        "json-overflowing-floats",
        "a design file's 1e400 reads as infinity",
        (Edit("_files.py", "            parse_float=_finite_float,\n", ""),),
        (f"{STRICT_JSON}[1e400]", f"{HOSTILE_FILE}[4-state-text]"),
    ),
    Mutation(
        "file-norms-unchecked",
        "a design file's hinf_norm and delayed_hinf_norm are not recomputed",
        (
            Edit(
                "synthesis/design_file.py",
                "        if not _same_norms(getattr(design, name), value):\n",
                "        if False:\n",
            ),
        ),
        (f"{HOSTILE_FILE}[24-state-hinf_norm]", f"{HOSTILE_FILE}[30-delay-delayed_hinf_norm]"),
    ),
    Mutation(
        "corollary-3-2-verified-from-certificate",
        "Corollary 3.2 is verified from the certificate's script variables, not the controller",
        (
            Edit(
                "synthesis/output_feedback.py",
                '    certificate = {"R": orig["R"], "S": orig["S"], "M": M, "g": orig["g"]}\n'
                "    verification = _rebuilt_3_2(",
                '    certificate = {"R": orig["R"], "S": orig["S"], "M": M, "g": orig["g"]}\n'
                '    certificate.update({k: orig[k] for k in ("sA", "sB", "sC")})\n'
                "    verification = _rebuilt_3_2(",
            ),
            Edit(
                "synthesis/output_feedback.py",
                "    N = _partner(R, S, M)\n",
                '    if "sA" in certificate:\n        return dict(certificate)\n'
                "    N = _partner(R, S, M)\n",
            ),
        ),
        (f"{EDITED_GAINS}[output]", f"{NEGATED}[Corollary 3.2]"),
    ),
    Mutation(
        "theorem-3-2-verified-from-certificate",
        "Theorem 3.2 is verified from the certificate's Kb, not Kb = K Pb of the gain",
        (
            Edit(
                "synthesis/delay_partitioned.py",
                "    certificate = {k: orig[k] for k in SYNTHESIS_POSITIVE}\n",
                '    certificate = {k: orig[k] for k in (*SYNTHESIS_POSITIVE, "Kb")}\n',
            ),
            Edit(
                "synthesis/delay_partitioned.py",
                '    orig["Kb"] = _gain(design, originals) @ orig["Pb"]\n',
                '    orig["Kb"] = design.certificate["Kb"]\n',
            ),
        ),
        (f"{EDITED_GAINS}[delay]", f"{NEGATED}[Theorem 3.2]"),
    ),
    Mutation(
        "corollary-5-2-verified-from-certificate",
        "Corollary 5.2 is verified from the certificate's Y_j, not Y_j = M_a0 K_j Pb",
        (
            Edit(
                "synthesis/fuzzy.py",
                '        certificate={k: value for k, value in orig.items() if k != "Y"},\n',
                "        certificate=dict(orig),\n",
            ),
            Edit(
                "synthesis/fuzzy.py",
                '    witness = {**c, "Y": [m_a0 * k @ c["Pb"] for k in gains]}\n',
                "    witness = dict(c)\n",
            ),
        ),
        (f"{EDITED_GAINS}[fuzzy]", f"{NEGATED}[Corollary 5.2]"),
    ),
    Mutation(
        "file-refusal-speaks-of-solver",
        "a design file whose certificate fails is refused as a solve, of solver margins",
        (
            Edit(
                "synthesis/design_file.py",
                '    """Refuses a certificate whose rebuilt inequalities do not all hold."""\n',
                '    """Refuses a certificate whose rebuilt inequalities do not all hold."""\n'
                "    from .lmi import check_verified\n\n"
                '    check_verified(verification, reader.source, "optimal")\n',
            ),
        ),
        (f"{HOSTILE}test_a_refused_certificate_speaks_of_the_file_not_of_a_solver",),
    ),
    Mutation(
        "export-c-shapes-unchecked",
        "export_c writes a law of its own size, whatever the plant's",
        (
            Edit(
                "c_export.py",
                "    if plant is None:\n        states, inputs = _law_size(law)\n",
                "    if True:\n        states, inputs = _law_size(law)\n",
            ),
        ),
        ("tests/test_c_export_hostile.py::test_a_law_that_does_not_fit_the_plant_writes_nothing",),
    ),
    Mutation(
        "export-c-says-clipped",
        "export_c's comment says the command is clipped for a law without a force limit",
        (
            Edit(
                "c_export.py",
                '        text = text.replace("LIMIT_NOTE", "")',
                '        text = text.replace("LIMIT_NOTE", " (clipped to the force limit)")',
            ),
        ),
        (
            "tests/test_c_export_hostile.py::"
            "test_without_a_force_limit_nothing_is_clipped_nor_said_to_be",
        ),
    ),
    Mutation(
        "cli-design-on-another-car",
        "the CLI runs a design on another vehicle without a word",
        (
            Edit(
                "cli/simulate.py",
                "    reason = inputs.off_certificate(design, args.design, model, file_settings, "
                "option)\n",
                "    reason = None\n",
            ),
        ),
        ("tests/test_cli_consistency.py::test_a_design_on_another_vehicle_is_refused",),
    ),
    Mutation(
        "cli-ignores-mass-ranges",
        "design state-feedback silently ignores a vehicle file's [mass_ranges]",
        (
            Edit(
                "cli/design.py",
                '    inputs.refuse_unused(file_settings, takes, f"design {args.theorem}", why)\n',
                "",
            ),
        ),
        ("tests/test_cli_consistency.py::test_mass_ranges_a_theorem_cannot_use_are_refused",),
    ),
    Mutation(
        "applied-force-is-the-command",
        "a run's applied force channel is the commanded force",
        (
            Edit(
                "results.py",
                '            u_applied=out["u_applied"],\n',
                '            u_applied=out["u"],\n',
            ),
        ),
        (
            "tests/test_force_limit.py::"
            "test_a_delay_longer_than_the_run_applies_nothing_whatever_is_commanded",
        ),
    ),
    Mutation(
        "constraints-ok-ignores-clipping",
        "constraints_ok is true for a run its law clipped",
        (
            Edit(
                "results.py",
                "        return self.z2_ok and self.force_ok and self.clipped is False\n",
                "        return self.z2_ok and self.force_ok\n",
            ),
        ),
        (
            "tests/test_force_limit.py::"
            "test_the_report_is_truthy_only_for_an_unclipped_run_within_its_limits",
        ),
    ),
    Mutation(
        "covers-every-road",
        "nothing tells a road outside the certified disturbance energy: covers is always True",
        (
            Edit(
                "synthesis/design.py",
                "        return self.road_energy(road, duration, dt, plant=plant) <= "
                "self.certified_energy\n",
                "        return True\n",
            ),
        ),
        (
            "tests/test_design_energy_and_rounding.py::"
            "test_a_big_bump_lies_outside_what_the_certificate_covers",
        ),
    ),
)

CONTROLS = tuple(dict.fromkeys(m.tests for m in MUTATIONS))
"""Each distinct set of catching tests, run once on the unmutated package."""


def package_copy(folder: Path) -> Path:
    """A copy of the package under test in ``folder`` (its bytecode caches left out) and the
    probe plugin beside it; ``folder``, to put first on the child's ``PYTHONPATH``."""
    shutil.copytree(PACKAGE, folder / "suspension", ignore=shutil.ignore_patterns("__pycache__"))
    (folder / "_mutation_probe.py").write_text(PROBE, encoding="utf-8")
    return folder


def apply(folder: Path, edit: Edit) -> None:
    """``edit`` applied to the copy in ``folder``; the harness fails loudly when its snippet
    does not occur exactly once (the code it mutates has moved or changed)."""
    path = folder / "suspension" / edit.file
    text = path.read_text(encoding="utf-8")
    count = text.count(edit.old)
    assert count == 1, f"{edit.file}: the mutated snippet occurs {count} times, expected once"
    path.write_text(text.replace(edit.old, edit.new), encoding="utf-8")


@dataclass(frozen=True)
class ChildRun:
    """A child pytest run: its exit status, its output and the package file it imported."""

    returncode: int
    output: str
    imported: str

    @property
    def summary(self) -> str:
        """pytest's summary line ('1 failed, 2 passed in 3.1s'), the output's last line."""
        lines = self.output.strip().splitlines()
        return lines[-1] if lines else ""


def run_tests(folder: Path, tests: tuple[str, ...]) -> ChildRun:
    """``tests`` run by ``python -m pytest -x`` from the repository with the package copy in
    ``folder`` first on the path; the environment variables that configure pytest (its
    options, an xdist worker's identity) are left out, so the child runs with its own options
    only."""
    probe = folder / "imported.txt"
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    env["PYTHONPATH"] = os.pathsep.join(filter(None, [str(folder), env.get("PYTHONPATH")]))
    env[PROBE_ENV] = str(probe)
    command = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider"]
    command += ["-p", "_mutation_probe", *tests]
    child = subprocess.run(
        command, cwd=ROOT, env=env, capture_output=True, text=True, timeout=CHILD_TIMEOUT
    )
    imported = probe.read_text(encoding="utf-8") if probe.exists() else ""
    return ChildRun(child.returncode, child.stdout + child.stderr, imported)


def mutated_run(folder: Path, mutation: Mutation) -> ChildRun:
    """The catching tests of ``mutation`` run on a copy of the package with its edits."""
    package_copy(folder)
    for edit in mutation.edits:
        apply(folder, edit)
    return run_tests(folder, mutation.tests)


def control_run(folder: Path, tests: tuple[str, ...]) -> ChildRun:
    """``tests`` run on an unmutated copy of the package."""
    return run_tests(package_copy(folder), tests)


class Children:
    """The child runs of the module's tests, each started once, side by side on the cores."""

    def __init__(self, factory, workers: int):
        self.factory = factory
        self.pool = ThreadPoolExecutor(max_workers=workers)
        self.started = {}

    def start(self, kind: str, subject):
        """The future (folder, ChildRun) of the run of ``kind`` ('mutation' or 'control') on
        ``subject`` (a Mutation, or a set of tests), started if it was not."""
        key = (kind, subject)
        if key not in self.started:
            folder = self.factory.mktemp(kind)
            run = mutated_run if kind == "mutation" else control_run
            self.started[key] = (folder, self.pool.submit(run, folder, subject))
        return self.started[key]

    def result(self, kind: str, subject) -> tuple[Path, ChildRun]:
        folder, future = self.start(kind, subject)
        return folder, future.result()


def _cores() -> int:
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


@pytest.fixture(scope="module")
def children(request, tmp_path_factory):
    """The module's child runs: outside pytest-xdist, every run the session selected is
    started at once, as many side by side as there are cores (at most MAX_CHILDREN); in an
    xdist worker, one at a time as its test comes."""
    in_worker = hasattr(request.config, "workerinput")
    workers = 1 if in_worker else max(1, min(_cores(), MAX_CHILDREN))
    runs = Children(tmp_path_factory, workers)
    if not in_worker:
        for item in request.session.items:
            params = getattr(getattr(item, "callspec", None), "params", {})
            if item.module is not request.module:
                continue
            if "mutation" in params:
                runs.start("mutation", params["mutation"])
            elif "tests" in params:
                runs.start("control", params["tests"])
    yield runs
    runs.pool.shutdown(wait=True, cancel_futures=True)


def imported_copy(run: ChildRun, folder: Path) -> None:
    """Asserts that the child's tests imported the package copy in ``folder``."""
    expected = (folder / "suspension" / "__init__.py").resolve()
    assert run.imported and Path(run.imported).resolve() == expected, (
        f"the child imported {run.imported!r}, not the copy {expected}:\n{run.output[-3000:]}"
    )


@pytest.mark.parametrize("mutation", MUTATIONS, ids=[m.name for m in MUTATIONS])
def test_the_suite_catches_the_bug_put_back(mutation, children):
    folder, run = children.result("mutation", mutation)
    imported_copy(run, folder)
    caught = run.returncode == 1 and re.search(r"\b\d+ failed\b", run.summary)
    assert caught, (
        f"not caught: {mutation.bug} (exit status {run.returncode}, summary "
        f"{run.summary!r}):\n{run.output[-3000:]}"
    )


@pytest.mark.parametrize("tests", CONTROLS, ids=[f"control-{i}" for i in range(len(CONTROLS))])
def test_the_catching_tests_pass_on_the_unmutated_package(tests, children):
    folder, run = children.result("control", tests)
    imported_copy(run, folder)
    assert run.returncode == 0, f"{tests} fail without a mutation:\n{run.output[-3000:]}"
    assert re.search(r"\b\d+ passed\b", run.summary), run.summary
    assert not re.search(r"\b(skipped|deselected|xfailed|xpassed)\b", run.summary), run.summary


def test_every_mutation_is_named_once_with_tests_that_exist_and_in_the_module_notes():
    names = [m.name for m in MUTATIONS]
    assert len(set(names)) == len(names)
    for m in MUTATIONS:
        assert m.edits and m.tests, m.name
        assert f"\n{m.name}\n" in __doc__, f"{m.name} is not in the module's notes"
        for test in m.tests:
            path, _, function = test.partition("::")
            source = (ROOT / path).read_text(encoding="utf-8")
            assert f"def {function.split('[')[0]}(" in source, test
