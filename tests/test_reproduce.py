"""The reproduction end to end: `suspension reproduce --quick` writes every figure and table
of the chapters implemented, with the headline numbers at their tolerances."""

import csv
import math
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
        assert len(rows) == (6 if name == "table_4_mc" else 4)


def test_on_a_dask_cluster_the_chapter_is_the_same(report, tmp_path):
    """`--scheduler`: the chapter and its Monte Carlo chunks as tasks on a real LocalCluster
    (two worker processes); every table and gamma byte for byte the local run's."""
    dask_distributed = pytest.importorskip("distributed")
    cluster = dask_distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    )
    with cluster:
        argv = ["reproduce", "--chapter", "4", "--quick", "--out", str(tmp_path)]
        assert cli.main([*argv, "--scheduler", cluster.scheduler_address]) == 0
    names = ["gammas.csv", *(f"tables/{t.name}" for t in (report / "tables").iterdir())]
    assert len(names) > 3
    for name in names:
        assert (tmp_path / name).read_bytes() == (report / name).read_bytes(), name
    assert sorted(p.name for p in (tmp_path / "designs").iterdir()) == sorted(
        p.name for p in (report / "designs").iterdir()
    )


def test_an_unreachable_scheduler_is_an_error_before_any_work(tmp_path, capsys):
    pytest.importorskip("distributed")
    argv = ["reproduce", "--chapter", "4", "--quick", "--out", str(tmp_path / "out")]
    assert cli.main([*argv, "--scheduler", "nonsense://nowhere"]) == 2
    assert "--scheduler nonsense://nowhere" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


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


def test_the_mass_table_certifies_each_nominal_gain_over_sampled_masses(report):
    rows = {r["gain"]: r for r in csv.DictReader((report / "tables" / "table_4_mass.csv").open())}
    assert set(rows) == {"standard K_s (ours, Corollary 4.2)", "printed K_s (4.33)", "LQR baseline"}
    ours = rows["standard K_s (ours, Corollary 4.2)"]
    assert float(ours["gamma_nominal"]) == pytest.approx(T.GAMMA_4_33, rel=0.03)
    assert ours["certified"] == "16/16"
    lo, med, hi = (float(ours[k]) for k in ("gamma_min", "gamma_median", "gamma_max"))
    # some sampled car is certified only above the nominal bound
    assert lo <= med <= hi and hi > float(ours["gamma_nominal"])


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
    summary = text.split("<section id='summary'>", 1)[1].split("</section>", 1)[0]
    assert "Wall time <b>" in summary and " s</b>" in summary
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


def test_chapter_6_figures_and_gamma(tmp_path):
    assert cli.main(["reproduce", "--chapter", "6", "--quick", "--out", str(tmp_path)]) == 0
    for n in range(4, 16):
        assert (tmp_path / "figures" / f"fig_6_{n}.png").stat().st_size > 10_000
    rows = {r["case"]: r for r in csv.DictReader((tmp_path / "gammas.csv").open())}
    assert float(rows["Theorem 6.1 (printed tyre rows k_s/F)"]["ours"]) == pytest.approx(
        T.GAMMA_6_4, rel=0.03
    )


def test_chapter_3_figures_tables_and_gammas(tmp_path):
    assert cli.main(["reproduce", "--chapter", "3", "--quick", "--out", str(tmp_path)]) == 0
    for n in range(1, 27):
        assert (tmp_path / "figures" / f"fig_3_{n}.png").stat().st_size > 10_000, n
    rows = {r["case"]: r for r in csv.DictReader((tmp_path / "gammas.csv").open())}
    for case, ref in (
        ("Theorem 3.2, m = 1 (3.37)", T.GAMMA_3_2["m1"]),
        ("Corollary 3.2 (3.77), controller I", T.GAMMA_3_77),
        ("Table 3.1, Theorem 3.4, d_bar = 20 ms", T.TABLE_3_1[0.020]),
    ):
        assert float(rows[case]["ours"]) == pytest.approx(ref, rel=0.03), case
    table = list(csv.DictReader((tmp_path / "tables" / "table_3_1.csv").open()))
    assert [float(r["d_bar_ms"]) for r in table] == [5, 10, 15, 20, 25]
    gammas = [float(r["ours"]) for r in table]
    assert gammas == sorted(gammas)  # a longer delay bound never helps
    for name, ref in (
        ("table_3_2", T.TABLE_3_2),
        ("table_3_3", T.TABLE_3_3),
        ("table_3_4", T.TABLE_3_4),
    ):
        rows = {r["grade"]: r for r in csv.DictReader((tmp_path / "tables" / f"{name}.csv").open())}
        for grade, (_, two) in ref.items():
            # controller II (Theorem 3.4, 20 ms) against the thesis's: within 20 %; our
            # controller I is a different point of the unattained infimum (docs)
            assert float(rows[grade]["II_ours"]) == pytest.approx(two, rel=0.2), (name, grade)
            # beyond the thesis: every loop is stable under 20 ms, and controller II beats
            # the passive car
            row = rows[grade]
            for col in ("I_ours", "II_ours", "passive_ours", "LQR_ours"):
                assert math.isfinite(float(row[col])), (name, grade, col)
            assert float(row["II_ours"]) < float(row["passive_ours"]), (name, grade)
    # the Monte Carlo beside Tables 3.2-3.4: its mean lands on the exact expectation, and a
    # simulated loop's RMS doubles from grade to grade (G_q quadruples; the loop is linear)
    mc = list(csv.DictReader((tmp_path / "tables" / "table_3_mc.csv").open()))
    assert {r["case"] for r in mc} == {"controller I", "controller II (20 ms)", "passive", "LQR"}
    for r in mc:
        for key in ("acc", "stroke", "tyre"):
            mean, exact = float(r[f"{key}_mean"]), float(r[f"{key}_exact"])
            assert mean == pytest.approx(exact, rel=0.1), (r["grade"], r["case"], key)
            assert float(r[f"{key}_p5"]) <= mean <= float(r[f"{key}_p95"])
    two = {r["grade"]: float(r["acc_mean"]) for r in mc if r["case"] == "passive"}
    assert two["C"] == pytest.approx(2 * two["B"], rel=1e-9)
    assert two["E"] == pytest.approx(8 * two["B"], rel=1e-9)
    # the bump runs behind Figs 3.2-3.4 and 3.14-3.21, summarised with their W_k RMS
    for name, cases in (("table_3_bump_half_car", 11), ("table_3_bump_quarter_car", 16)):
        rows = list(csv.DictReader((tmp_path / "tables" / f"{name}.csv").open()))
        assert len(rows) == cases, name
        for r in rows:
            wk = next(float(v) for k, v in r.items() if k.startswith("wk_rms_"))
            peak = next(float(v) for k, v in r.items() if k.startswith("peak_"))
            assert 0 < wk < peak, (name, r["case"])


def test_the_report_renders_in_a_headless_browser(report, tmp_path):
    """Debian's chromium draws index.html: the page is not blank and its figures load (a page
    with broken images renders as mostly white)."""
    from matplotlib.image import imread

    from suspension import report as rep

    if rep.browser() is None:
        pytest.skip("chromium is not installed (the README's test command installs it)")
    png = rep.screenshot(report / "index.html", tmp_path / "shot.png", height=2400)
    image = imread(png)
    assert image.shape[:2] == (2400, 1200)
    grey = image[..., :3].mean(axis=2)
    assert grey.std() > 0.05  # text, tables and plots, not an empty page
    assert (grey < 0.5).mean() > 0.01  # enough dark ink: tables and curves


def test_numbers_md_carries_every_gamma_and_table_of_the_report(report):
    text = (report / "numbers.md").read_text()
    from suspension import report as rep

    assert text.startswith(rep.DOCS_BEGIN) and text.rstrip().endswith(rep.DOCS_END)
    with (report / "gammas.csv").open() as fh:
        for row in csv.DictReader(fh):
            line = next(ln for ln in text.splitlines() if ln.startswith(f"| {row['case']} |"))
            cells = [c.strip() for c in line.strip("|").split("|")]
            assert float(cells[1]) == pytest.approx(float(row["thesis"]), abs=5e-5)
            assert float(cells[2]) == pytest.approx(float(row["ours"]), abs=5e-5)
            assert cells[4] == "yes"
    for name in ("table_4_1", "table_4_2", "table_4_mc"):
        assert f"(`tables/{name}.csv`)" in text
    assert "quick (`--quick`) mode" in text


def test_update_docs_replaces_only_the_generated_section(report, tmp_path):
    from suspension import report as rep

    doc = tmp_path / "reproduction.md"
    doc.write_text(
        f"# notes\n\nhand-written\n\n{rep.DOCS_BEGIN}\nold numbers\n{rep.DOCS_END}\n\ntail\n"
    )
    rep.update_docs(doc, (report / "numbers.md").read_text())
    text = doc.read_text()
    assert text.startswith("# notes\n\nhand-written\n\n") and text.endswith(
        f"{rep.DOCS_END}\n\ntail\n"
    )
    assert "old numbers" not in text and "Corollary 4.2 (4.33), standard K_s" in text
    rep.update_docs(doc, (report / "numbers.md").read_text())
    assert doc.read_text() == text  # idempotent
    bare = tmp_path / "bare.md"
    bare.write_text("no markers here\n")
    with pytest.raises(ValueError, match="no generated section"):
        rep.update_docs(bare, "x")
    # the command checks the file before spending minutes on the run
    assert (
        cli.main(
            ["reproduce", "--chapter", "6", "--out", str(tmp_path), "--update-docs", str(bare)]
        )
        == 2
    )
