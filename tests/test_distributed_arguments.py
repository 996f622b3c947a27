"""The cluster API checks its arguments before any work: anything but a `distributed.Client`
(an address string, None where a cluster is needed, any object) is a SettingsError naming
`client` and the expected type, and so are the parts of `BatchResult.concatenate`. No cluster
is started here."""

import pytest

import suspension as s
from suspension import distributed, roads, synthesis
from suspension import thesis as T
from suspension.results import BatchResult

pytest.importorskip("distributed")

ROAD = roads.Bump()
LAW = s.StateFeedback(T.K_4_33, u_max=1500.0)
GRID = {"u_max": [1000.0, 1500.0]}


class LooksLikeAClient:
    """Has a map and a submit, but is not a Client: it must not be called."""

    def map(self, *args, **kwargs):
        raise AssertionError("map called on a non-client")

    def submit(self, *args, **kwargs):
        raise AssertionError("submit called on a non-client")


NOT_CLIENTS = [
    ("tcp://x", "got the string 'tcp://x'; connect first"),
    ("", "got the string ''"),
    (object(), "got object"),
    (3, "got int"),
    ([], "got list"),
    (LooksLikeAClient(), "got LooksLikeAClient"),
]


@pytest.mark.parametrize(("client", "words"), [(None, "got NoneType"), *NOT_CLIENTS])
def test_simulate_batch_needs_a_client(client, words):
    with pytest.raises(s.SettingsError, match="^client: expected a distributed.Client") as e:
        distributed.simulate_batch(client, s.QuarterCar(), LAW, ROAD, 1.0, n_runs=2)
    assert words in str(e.value)


@pytest.mark.parametrize(("client", "words"), NOT_CLIENTS)
def test_sweep_needs_a_client_or_none(client, words):
    with pytest.raises(s.SettingsError, match="^client: expected a distributed.Client") as e:
        distributed.sweep(client, synthesis.state_feedback, GRID, plant=s.QuarterCar())
    assert words in str(e.value)


def test_the_client_is_checked_before_the_other_arguments():
    with pytest.raises(s.SettingsError, match="^client"):
        distributed.simulate_batch("tcp://x", s.QuarterCar(), LAW, ROAD, 1.0, task_size=0)
    with pytest.raises(s.SettingsError, match="^client"):
        distributed.sweep("tcp://x", synthesis.state_feedback, [1, 2])


@pytest.mark.parametrize("design_function", [None, "state_feedback", 3])
def test_sweep_needs_a_design_function(design_function):
    with pytest.raises(s.SettingsError, match="^design_function: expected a synthesis"):
        distributed.sweep(None, design_function, GRID, plant=s.QuarterCar())


@pytest.fixture(scope="module")
def batch():
    return s.simulate_batch(s.QuarterCar(), LAW, ROAD, 0.5, n_runs=2)


@pytest.mark.parametrize(
    ("parts", "named"),
    [
        (lambda b: [b, "x"], "parts[1]: expected a BatchResult, got str"),
        (lambda b: [None], "parts[0]: expected a BatchResult, got NoneType"),
        (lambda b: [b, b, [b]], "parts[2]: expected a BatchResult, got list"),
        (lambda b: [b, b[0]], "parts[1]: expected a BatchResult, got SimulationResult"),
        (lambda b: "xy", "parts: expected a sequence of BatchResult, got str"),
        (lambda b: None, "parts: expected a sequence of BatchResult, got NoneType"),
        (lambda b: 3, "parts: expected a sequence of BatchResult, got int"),
        (lambda b: b, "parts[0]: expected a BatchResult, got SimulationResult"),
        (lambda b: {"a": b}, "parts: expected a sequence of BatchResult, got dict"),
    ],
)
def test_concatenate_names_the_part_that_is_not_a_batch(batch, parts, named):
    with pytest.raises(s.SettingsError) as e:
        BatchResult.concatenate(parts(batch))
    assert str(e.value) == named


def test_concatenate_still_joins_batches(batch):
    whole = BatchResult.concatenate([batch, batch])
    assert len(whole) == 2 * len(batch) and whole.seeds == batch.seeds * 2
