"""The report as a reader meets it: a summary first (what was reproduced, what was not and
why, the run), numbers for reading (percent with two decimals, 5 significant digits, units in
the headers; the CSV files keep every digit), rows beyond the tolerance highlighted with their
reason, unverified results marked, a table of contents, captioned figures and wide tables
scrolling in their own box; checked in the page's source, in numbers.md and in a real
headless chromium."""

import csv
import json
import subprocess

import pytest

from suspension import cli
from suspension import report as rep
from suspension.experiments.base import ChapterResult, Gamma, Table

PHYSICAL = "Theorem 6.1 (physical tyre rows k_t/F)"


@pytest.fixture(scope="module")
def chapter_6(tmp_path_factory):
    """The quick Chapter 6 report: its physical-tyre-row design lies 11.9 % above the thesis."""
    out = tmp_path_factory.mktemp("chapter_6")
    assert cli.main(["reproduce", "--chapter", "6", "--quick", "--out", str(out)]) == 0
    return out


def made_up(tmp_path):
    """A report of made-up results: one gamma reproduced, one outside 3 %, one unverified, and
    a table with a difference beyond its tolerance."""
    res = ChapterResult("9", "Made up", doc="Chapter 9: notes")
    res.gammas = [
        Gamma("within", 10.0, 10.123456789, True, 9.5, solver="clarabel"),
        Gamma("outside", 10.0, 11.0, True, note="a different problem", solver="clarabel"),
        Gamma("failed", 10.0, 10.01, False, note="the rebuilt LMI fails", solver="sdpa"),
    ]
    rows = [
        {"d_bar_ms": 5, "thesis": 1.0, "ours": 1.0123456789, "rel_diff": 0.0123456789},
        {"d_bar_ms": 25, "thesis": 1.0, "ours": 1.0987654321, "rel_diff": 0.0987654321},
    ]
    columns = ["d_bar_ms", "thesis", "ours", "rel_diff"]
    table = Table("table_9_1", "Table 9.1: made up", columns, rows, units={"d_bar_ms": "ms"})
    table.tolerance, table.outside = 0.03, "the steep end"
    res.tables = [table]
    index = rep.write([res], tmp_path, 12.3, quick=True)
    return index.read_text(), (tmp_path / "numbers.md").read_text()


def probe(index, width: int) -> dict:
    """What chromium renders of ``index`` at ``width`` px: a script beside the page's own
    content measures it and writes its findings into the DOM, which chromium dumps."""
    script = """<script>
    const rows = [...document.querySelectorAll('tr.outside, tr.unverified')];
    const box = document.querySelector('.scroll');
    const facts = {
      first_heading: document.querySelector('h2').textContent,
      summary_top: document.getElementById('summary').getBoundingClientRect().top,
      page_wider_than_window: document.documentElement.scrollWidth > window.innerWidth,
      widest_box_scrolls: [...document.querySelectorAll('.scroll')].some(
        b => b.scrollWidth > b.clientWidth + 1),
      highlighted: rows.map(r => [r.cells[0].textContent,
                                  getComputedStyle(r.cells[0]).backgroundColor,
                                  r.cells[r.cells.length - 1].textContent]),
      plain_background: getComputedStyle(document.querySelector('tbody td')).backgroundColor,
      captions: [...document.querySelectorAll('figure figcaption')].map(c => c.textContent),
      contents: [...document.querySelectorAll('#contents a')].map(a => a.getAttribute('href')),
    };
    const out = document.createElement('pre');
    out.id = 'probe';
    out.textContent = JSON.stringify(facts);
    document.body.appendChild(out);
    </script>"""
    page = index.parent / "probe.html"
    page.write_text(index.read_text().replace("</body>", script + "</body>"))
    dom = subprocess.run(
        [
            rep.browser(),
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            f"--window-size={width},1000",
            "--dump-dom",
            page.resolve().as_uri(),
        ],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    text = dom.split('<pre id="probe">', 1)[1].split("</pre>", 1)[0]
    return json.loads(text.replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">"))


def test_the_summary_opens_the_page_and_names_each_gamma_not_reproduced(chapter_6):
    html = (chapter_6 / "index.html").read_text()
    summary = html.split("<section id='summary'>", 1)[1].split("</section>", 1)[0]
    assert html.index("<section id='summary'>") < html.index("<nav id='contents'>")
    assert "<b>2 of 3</b> thesis gammas reproduced" in summary
    assert f"{PHYSICAL}</a>: <span class='status'>+11.91 %</span>" in summary
    assert "the thesis computed with the printed rows k_s/F" in summary
    assert "docs/reproduction.md § Models (Chapter 2)" in summary
    for fact in ("Wall time", "suspension 0.", "solvers clarabel", " UTC", "cores", "CPython"):
        assert fact in summary, fact


def test_the_gammas_outside_the_tolerance_are_highlighted_with_their_reason(chapter_6):
    html = (chapter_6 / "index.html").read_text()
    row = html.split("<tr class='outside' id='gamma-3'>", 1)[1].split("</tr>", 1)[0]
    assert PHYSICAL in row and "+11.91 %" in row
    assert "outside the tolerance: a different problem" in row
    assert html.count("<tr class='outside'") == 1  # the two others are within 3 %


def test_in_chromium_the_summary_comes_first_and_the_miss_is_coloured(chapter_6):
    if rep.browser() is None:
        pytest.skip("chromium is not installed (the README's test command installs it)")
    facts = probe(chapter_6 / "index.html", width=900)
    assert facts["first_heading"] == "Summary" and facts["summary_top"] < 200
    (case, colour, reason), *others = facts["highlighted"]
    assert case == PHYSICAL and not others
    assert colour != facts["plain_background"] and colour != "rgba(0, 0, 0, 0)"
    assert reason.startswith("outside the tolerance: a different problem")
    # the bump table is wider than 900 px: it scrolls in its box, the page does not
    assert facts["widest_box_scrolls"] and not facts["page_wider_than_window"]
    assert len(facts["captions"]) == 12 and facts["captions"][0].startswith("Fig. 6.4: ")
    assert facts["contents"][:2] == ["#gammas", "#chapter-6"]
    assert "#fig_6_15" in facts["contents"] and "#table_6_bump" in facts["contents"]


def test_an_unverified_result_and_a_table_row_beyond_tolerance_cannot_be_missed(tmp_path):
    html, md = made_up(tmp_path)
    summary = html.split("<section id='summary'>", 1)[1].split("</section>", 1)[0]
    assert "<b>1 of 3</b> thesis gammas reproduced" in summary
    assert "<b>1</b> outside 3 %, <b>1</b> not verified" in summary
    assert "<span class='status'>NOT VERIFIED</span> the rebuilt LMI fails" in summary
    assert "1 table rows hold a value beyond 3 %" in summary
    assert "solvers clarabel" in summary and "sdpa" in summary
    assert "<tr class='unverified' id='gamma-3'>" in html
    assert "NOT VERIFIED: the rebuilt LMI fails" in html
    # the table: the 25 ms row highlighted, its difference in bold, the reason beside it
    row = html.split("<tr class='outside'><td>25</td>", 1)[1].split("</tr>", 1)[0]
    assert "<td class='beyond'>+9.88 %</td>" in row and "the steep end" in row
    assert "<th>d bar (ms)</th>" in html and "<th>rel diff (%)</th>" in html
    assert "<td>1.0123</td>" in html and "<td>+1.23 %</td>" in html  # 5 digits, percent
    # numbers.md says the same
    assert "**Summary.** 1 of 3 thesis gammas reproduced" in md
    assert "- Chapter 9, failed: +0.10 % (NOT VERIFIED): the rebuilt LMI fails" in md
    assert "([notes](#chapter-9-notes))" in md
    assert "| outside | 10.0000 | 11.0000 | **+10.00 %** (beyond 3 %) | yes |" in md
    assert "| failed | 10.0000 | 10.0100 | +0.10 % | **NO** |" in md
    assert "| 25 | 1 | 1.0988 | **+9.88 %** | the steep end |" in md
    assert "| d bar (ms) | thesis | ours | rel diff (%) | beyond 3 % |" in md


def test_the_csv_files_keep_every_digit(tmp_path):
    made_up(tmp_path)
    gammas = list(csv.DictReader((tmp_path / "gammas.csv").open()))
    assert float(gammas[0]["ours"]) == 10.123456789
    table = list(csv.DictReader((tmp_path / "tables" / "table_9_1.csv").open()))
    assert float(table[1]["rel_diff"]) == 0.0987654321
