"""Verification rebuilds every theorem's inequalities from the law that runs: the gains, the
controller matrices and the measurement matrix the design hands to ``controller()``, with the
certificate's matrices only as the witness. A file whose law was edited, while its certificate
was kept, is refused on load."""

import json

import numpy as np
import pytest

import suspension as s
from suspension import synthesis as syn
from suspension import thesis as T
from suspension.errors import SuspensionError

QUARTER = s.QuarterCar()
FUZZY = dict(delay_max=0.01, mu=0.1, stroke_limit=0.1)

OF = dict(C=T.MEASUREMENT_3_77, u_max=1000, stroke_limit=0.1)
DESIGNS = {
    "Corollary 4.2": lambda: syn.state_feedback(QUARTER, u_max=1000, stroke_limit=0.1),
    "Corollary 3.2": lambda: syn.output_feedback(QUARTER, **OF),
    "Theorem 3.4": lambda: syn.output_feedback(QUARTER, delay_max=5e-3, **OF),
    "Theorem 3.2": lambda: syn.delay_partitioned_state_feedback(
        QUARTER, delay_min=2e-3, delay_max=6e-3, stroke_limit=0.1
    ),
    "Corollary 5.2": lambda: syn.fuzzy_state_feedback(QUARTER, T.RANGES_5_5, **FUZZY),
    "Theorem 5.2": lambda: syn.fuzzy_state_feedback(
        QUARTER, T.RANGES_5_5, fault=(0.1, 0.5), **FUZZY
    ),
    "Theorem 4.2": lambda: syn.fault_tolerant_state_feedback(
        QUARTER, u_max=1000, stroke_limit=0.1, generator=T.GENERATOR_4_4, modes=T.MODES_4_35
    ),
}

SOLVED = {}


def document(theorem: str) -> dict:
    """The design file of ``theorem``'s design (solved once for the module), as JSON data."""
    if theorem not in SOLVED:
        SOLVED[theorem] = DESIGNS[theorem]().to_json()
    return json.loads(SOLVED[theorem])


def mapped(encoded, f):
    """``encoded`` (a design file's law) with ``f`` applied to every array in it."""
    if isinstance(encoded, dict) and "__array__" in encoded:
        return {**encoded, "__array__": f(np.array(encoded["__array__"], dtype=float)).tolist()}
    if isinstance(encoded, dict):
        return {k: mapped(v, f) if k != "__law__" else v for k, v in encoded.items()}
    if isinstance(encoded, list) and encoded and isinstance(encoded[0], dict):
        return [mapped(v, f) for v in encoded]
    return encoded


def loaded(doc: dict):
    return syn.Design.from_json(json.dumps(doc))


@pytest.mark.parametrize("theorem", sorted(DESIGNS))
def test_the_file_as_written_loads_verified(theorem):
    assert loaded(document(theorem)).verified


@pytest.mark.parametrize("theorem", sorted(DESIGNS))
def test_a_negated_law_is_refused(theorem):
    doc = document(theorem)
    law = doc["design"]["K"]
    if isinstance(law, dict) and law.get("__law__") == "OutputFeedback":
        law["Cc"] = mapped(law["Cc"], lambda a: -a)  # its gain, u = Cc x_c
    else:
        doc["design"]["K"] = mapped(law, lambda a: -a)
    with pytest.raises(SuspensionError, match="inequalit"):
        loaded(doc)


@pytest.mark.parametrize("theorem", ["Corollary 3.2", "Theorem 3.4"])
def test_an_output_feedback_with_another_state_matrix_is_refused(theorem):
    doc = document(theorem)
    law = doc["design"]["K"]
    law["Ac"] = mapped(law["Ac"], lambda a: 50 * np.abs(a))
    with pytest.raises(SuspensionError, match="inequalit"):
        loaded(doc)


@pytest.mark.parametrize("theorem", ["Corollary 3.2", "Theorem 3.4"])
def test_an_output_feedback_reading_other_sensors_is_refused(theorem):
    doc = document(theorem)
    other = lambda a: a * np.array([1.0, 1.0, 0.5, 1.0])  # noqa: E731
    doc["design"]["K"]["C"] = mapped(doc["design"]["K"]["C"], other)
    with pytest.raises(SuspensionError, match="C"):
        loaded(doc)
    doc["design"]["settings"]["C"] = mapped(doc["design"]["settings"]["C"], other)
    with pytest.raises(SuspensionError, match="inequalit"):
        loaded(doc)


@pytest.mark.parametrize("theorem", ["Corollary 3.2", "Theorem 3.4"])
def test_the_certificate_of_an_output_feedback_is_only_its_witness(theorem):
    """The change of variables is computed from the controller: the certificate carries no
    script-A, -B, -C that a file could edit apart from the law."""
    design = syn.Design.from_json(json.dumps(document(theorem)))
    assert not {"sA", "sAd", "sB", "sC"} & set(design.certificate)


def test_a_fuzzy_design_is_verified_for_its_fault_interval():
    """Theorem 5.2's gains act through M_a0 = (lo + hi) / 2 of the settings' interval: the
    same gains claimed for another interval are refused."""
    doc = document("Theorem 5.2")
    doc["design"]["settings"]["fault"] = [0.4, 0.9]
    with pytest.raises(SuspensionError, match="inequalit"):
        loaded(doc)


def test_a_reliable_fuzzy_file_cannot_drop_its_fault():
    """A Theorem 5.2 file whose fault ratio J_a is removed would be checked by the fault-free
    conditions while it claims the interval: J_a is taken from the interval as the synthesis
    takes it, and refused when below it."""
    doc = document("Theorem 5.2")
    doc["design"]["settings"]["fault_ratio"] = None  # J_a recomputed: the same conditions
    assert loaded(doc).verified
    doc["design"]["settings"]["fault_ratio"] = 0.2  # below (0.5 - 0.1) / (0.5 + 0.1)
    with pytest.raises(SuspensionError, match="fault_ratio"):
        loaded(doc)


def test_a_fuzzy_file_must_match_its_theorem_to_its_fault():
    doc = document("Corollary 5.2")
    doc["design"]["theorem"] = "Theorem 5.2"
    with pytest.raises(SuspensionError, match="fault"):
        loaded(doc)


def test_a_delay_free_output_feedback_has_no_delayed_term():
    """Corollary 3.2's controller (3.58) has no Acd: a file that splits Ac into Ac - X and
    Acd = X keeps the delay-free loop but diverges under a delay, and is refused."""
    doc = document("Corollary 3.2")
    law = doc["design"]["K"]
    ac = np.array(law["Ac"]["__array__"])
    law["Ac"] = mapped(law["Ac"], lambda a: 0.5 * a)
    law["Acd"] = mapped(law["Acd"], lambda a: 0.5 * ac)
    with pytest.raises(SuspensionError, match="Acd"):
        loaded(doc)
