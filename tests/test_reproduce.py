"""The reproduction end to end: `suspension reproduce --quick` writes every figure and table
of the chapters implemented, with the headline numbers at their tolerances."""

import csv
from html.parser import HTMLParser

import pytest

from suspension import cli
from suspension import thesis as T


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    assert cli.main(["reproduce", "--chapter", "4", "--quick", "--out", str(out)]) == 0
    return out


def test_every_chapter_4_figure_and_table_is_written(report):
    for n in range(1, 8):
        png = report / "figures" / f"fig_4_{n}.png"
        assert png.stat().st_size > 10_000, png  # a drawn figure, not an empty canvas
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    for name in ("table_4_1", "table_4_2", "table_4_mc"):
        with (report / "tables" / f"{name}.csv").open() as fh:
            rows = list(csv.DictReader(fh))
        assert len(rows) == 4


def test_gammas_csv_puts_ours_beside_the_thesis(report):
    with (report / "gammas.csv").open() as fh:
        reader = csv.DictReader(fh)
        assert reader.fieldnames == ["case", "thesis", "ours", "rel_diff", "verified", "hinf_norm"]
        rows = {r["case"]: r for r in reader}
    standard = rows["Corollary 4.2 (4.33), standard K_s"]
    assert float(standard["thesis"]) == T.GAMMA_4_33
    assert float(standard["ours"]) == pytest.approx(T.GAMMA_4_33, rel=0.03)
    assert float(standard["hinf_norm"]) <= float(standard["ours"])
    for row in rows.values():
        assert row["verified"] == "True"
        assert abs(float(row["rel_diff"])) < 0.03  # every Chapter 4 value within 3 %
    table = {
        r["generator"]: r for r in csv.DictReader((report / "tables" / "table_4_1.csv").open())
    }
    assert float(table["5 Xi"]["ours"]) < float(table["2 Xi"]["ours"])  # faster switching helps


def test_the_monte_carlo_shows_the_fault_tolerant_gain_helping(report):
    rows = {r["case"]: r for r in csv.DictReader((report / "tables" / "table_4_mc.csv").open())}
    passive = float(rows["passive"]["rms_acc_mean"])
    faulty_standard = float(rows["standard K_s, Markov faults"]["rms_acc_mean"])
    tolerant = float(rows["fault-tolerant K_ai, Markov faults"]["rms_acc_mean"])
    assert tolerant < faulty_standard < passive


def test_index_html_links_every_figure_and_reports_the_wall_time(report):
    class Links(HTMLParser):
        def __init__(self):
            super().__init__()
            self.images = []

        def handle_starttag(self, tag, attrs):
            if tag == "img":
                self.images.append(dict(attrs)["src"])

    text = (report / "index.html").read_text()
    parser = Links()
    parser.feed(text)
    assert sorted(parser.images) == sorted(f"figures/fig_4_{n}.png" for n in range(1, 8))
    for src in parser.images:
        assert (report / src).exists()
    assert "Wall time of the whole reproduction" in text
    assert "8.1706" in text  # the thesis value beside ours


@pytest.fixture(scope="module")
def report5(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction5")
    assert cli.main(["reproduce", "--chapter", "5", "--quick", "--out", str(out)]) == 0
    return out


def test_chapter_5_figures_tables_and_gammas(report5):
    for n in range(2, 10):
        assert (report5 / "figures" / f"fig_5_{n}.png").stat().st_size > 10_000
    rows = {r["case"]: r for r in csv.DictReader((report5 / "gammas.csv").open())}
    fuzzy = rows["Corollary 5.2 (5.29), fuzzy"]
    assert float(fuzzy["ours"]) == pytest.approx(T.GAMMA_5_29, rel=0.03)
    j08 = rows["Theorem 5.2, J_a = 0.8 (the reading the printed value matches)"]
    assert float(j08["ours"]) == pytest.approx(T.GAMMA_5_32, rel=0.03)


def test_tables_5_2_to_5_4_match_the_thesis_in_the_quick_monte_carlo(report5):
    """Quick mode: 8 roads of 20 s, whose mean has about 6 % standard error (a 20 s run
    spreads about 18 %), so 20 % is a 3-sigma tolerance; the full run uses 64 roads of 100 s."""
    for name, ref in (
        ("table_5_2", T.TABLE_5_2),
        ("table_5_3", T.TABLE_5_3),
        ("table_5_4", T.TABLE_5_4),
    ):
        rows = {r["grade"]: r for r in csv.DictReader((report5 / "tables" / f"{name}.csv").open())}
        assert list(rows) == ["B", "C", "D", "E"]
        for grade, (passive, fuzzy, reliable) in ref.items():
            row = rows[grade]
            assert float(row["passive_thesis"]) == passive
            for s, value in (("passive", passive), ("fuzzy", fuzzy), ("reliable", reliable)):
                assert float(row[f"{s}_ours"]) == pytest.approx(value, rel=0.2), (name, grade, s)
            if name == "table_5_2":
                ours = [float(row[f"{s}_ours"]) for s in ("reliable", "fuzzy", "passive")]
                assert ours == sorted(ours)  # reliable < fuzzy < passive, as in the thesis
