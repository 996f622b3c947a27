"""Names and values that reach the report's text make no markup: in index.html every name is
escaped text (no element or attribute beyond the ones the page writes), in numbers.md every
table row keeps its columns and no name opens markup, in the CSV files every cell reads back
as written and no text cell starts a spreadsheet formula; ids that name files are checked
before anything is written."""

import csv
import importlib
import math
import re
from html.parser import HTMLParser

import pytest

from suspension import report as rep
from suspension.errors import FileFormatError
from suspension.experiments.base import ChapterResult, Figure, Gamma, Panel, Series, Table
from suspension.report import csv_files, markdown
from suspension.report.summary import summarise

HOSTILE = [
    "</td><script>alert(1)</script>",
    '"><img src=x onerror=1>',
    "'><img src=x onerror=1>",
    "| x |",
    "=cmd|' /C calc'!A0",
    "+1+2",
    "-2+3",
    "@SUM(A1)",
    "\tTAB",
    "line\nbreak\r\nand\rmore",
    "nul\x00byte",
    "*bold* _it_ `code` [link](http://x) # h \\",
    "<!-- END generated numbers -->",
    "x" * 5000,
]


def chapter(names: list[str]) -> ChapterResult:
    """A made-up chapter whose every name, title, note and text cell is one of ``names``
    (cycled): the same structure whatever the names."""
    pick = iter(names * 8)

    def n() -> str:
        return next(pick)

    res = ChapterResult(n(), n(), notes=[n(), n()], doc=n())
    res.gammas = [
        Gamma(n(), 10.0, 10.1, True, 9.5, note=n(), solver=n(), doc=n()),
        Gamma(n(), 10.0, 12.0, True, note=n(), solver=n(), doc=n()),
        Gamma(n(), 10.0, 10.0, False, note=n(), solver=n(), doc=n()),
    ]
    columns = [n(), n(), "rel_diff", "verified"]
    rows = [
        {columns[0]: n(), columns[1]: 1.5, "rel_diff": 0.5, "verified": False, "note": n()},
        {columns[0]: n(), columns[1]: -2.0, "rel_diff": 0.01, "verified": True},
    ]
    table = Table("table_9_1", n(), columns, rows, note=n(), units={columns[1]: n()})
    table.tolerance, table.outside = 0.03, n()
    series = [Series(n(), [0.0, 1.0], [0.0, 1.0]), Series(n(), [0.0, 1.0], [1.0, 0.0])]
    res.tables = [table]
    res.figures = [Figure("fig_9_1", n(), [Panel(n(), series, xlabel=n())], note=n())]
    return res


page = importlib.import_module("suspension.report.page")  # the package exports page() too

BENIGN = [f"name{k}" for k in range(len(HOSTILE))]


class Elements(HTMLParser):
    """The elements of an HTML text: each start tag with its attributes' names, and the
    values of its href and src attributes."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.links = [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, tuple(sorted(k for k, _ in attrs))))
        self.links += [v for k, v in attrs if k in ("href", "src")]


def elements(html: str) -> Elements:
    parser = Elements()
    parser.feed(html)
    parser.close()
    return parser


def _summary(res):
    return summarise([res], 12.3, True)


GENERATORS = {
    "summary_html": lambda res, out: page.summary_html(_summary(res), out),
    "contents_html": lambda res, out: page.contents_html([res]),
    "gammas_html": lambda res, out: page.gammas_html([res]),
    "table_html": lambda res, out: page.table_html(res.tables[0]),
    "figure_html": lambda res, out: page.figure_html(res.figures[0]),
    "chapter_html": lambda res, out: page.chapter_html(res),
    "page": lambda res, out: page.page([res], _summary(res), out),
}


@pytest.mark.parametrize("generator", sorted(GENERATORS))
def test_page_names_are_text(generator, tmp_path):
    """The page's generators write the same elements and attributes whatever the names: a
    hostile name is escaped text, never a tag or an attribute; every link is an anchor of the
    page or a file the report writes."""
    make = GENERATORS[generator]
    hostile = elements(make(chapter(HOSTILE), tmp_path))
    benign = elements(make(chapter(BENIGN), tmp_path))
    assert hostile.tags == benign.tags
    for link in hostile.links:
        assert link.startswith("#") or link == "figures/fig_9_1.png", link
    assert "\x00" not in make(chapter(HOSTILE), tmp_path)


def _pipes(line: str) -> int:
    """The unescaped '|' of a Markdown line (a backslash escapes the next character)."""
    count, k = 0, 0
    while k < len(line):
        if line[k] == "\\":
            k += 2
            continue
        count += line[k] == "|"
        k += 1
    return count


def _unescaped(line: str, chars: str) -> list[str]:
    """The characters of ``chars`` that ``line`` holds without a backslash before them."""
    found, k = [], 0
    while k < len(line):
        if line[k] == "\\":
            k += 2
            continue
        if line[k] in chars:
            found.append(line[k])
        k += 1
    return found


def _numbers(names):
    res = chapter(names)
    return markdown.numbers_markdown([res], 12.3, True, _summary(res))


def test_markdown_tables_keep_their_columns():
    """Every row of every table in numbers.md has its header's number of columns, and each
    table has its rows (a line break or a '|' in a name splits or widens none)."""
    lines = _numbers(HOSTILE).splitlines()
    tables, current = [], []
    for line in [*lines, ""]:
        if line.startswith("|"):
            current.append(line)
        elif current:
            tables.append(current)
            current = []
    assert [len(t) for t in tables] == [5, 4]  # header, rule, rows
    for table in tables:
        assert {_pipes(row) for row in table} == {_pipes(table[0])}, table


def test_markdown_names_open_no_markup():
    """Outside the markers, no name leaves in numbers.md an unescaped character that opens
    HTML, a code span, a link or a heading, and the text has as many lines as with plain
    names; the markers stand once each."""
    text, plain = _numbers(HOSTILE), _numbers(BENIGN)
    assert len(text.splitlines()) == len(plain.splitlines())
    assert text.count(markdown.DOCS_BEGIN) == 1 and text.count(markdown.DOCS_END) == 1
    body = text.replace(markdown.DOCS_BEGIN, "").replace(markdown.DOCS_END, "")
    body = re.sub(r"\]\(#[\w-]*\)", "", body)  # the links the generator writes
    body = body.replace("[Chapter ", "").replace("([notes", "(").replace("\n### ", "\n")
    for line in body.splitlines():
        assert not _unescaped(line, "<>[]#"), line
    assert "\x00" not in text


def test_markdown_renders_no_element_of_a_name():
    """numbers.md rendered (markdown-it, HTML allowed) has the same elements whatever the
    names."""
    markdown_it = pytest.importorskip("markdown_it")
    md = markdown_it.MarkdownIt("commonmark").enable("table")
    hostile = elements(md.render(_numbers(HOSTILE)))
    benign = elements(md.render(_numbers(BENIGN)))
    assert [t for t, _ in hostile.tags] == [t for t, _ in benign.tags]


def _expected(v) -> str:
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, bool):
        return str(v)
    return "'" + v if v[:1] in ("=", "+", "-", "@", "\t", "\r") else v


def _read(path):
    with path.open(newline="") as fh:
        return list(csv.reader(fh))


def test_csv_table_reads_back(tmp_path):
    """A table's CSV reads back (csv module) to its cells: every digit, the names as written,
    a text cell starting a formula (= + - @ tab CR) behind a leading "'"; numbers keep their
    sign."""
    table = chapter(HOSTILE).tables[0]
    path = tmp_path / "t.csv"
    csv_files.write_table(table, path)
    expected = [[_expected(c) for c in table.columns]]
    expected += [[_expected(r.get(c)) for c in table.columns] for r in table.rows]
    assert _read(path) == expected
    assert expected[2][1] == "-2.0"


def test_csv_gammas_read_back(tmp_path):
    """gammas.csv reads back to each gamma's case and numbers, a formula case quoted out."""
    res = chapter(HOSTILE)
    path = tmp_path / "gammas.csv"
    csv_files.write_gammas([res], path)
    rows = _read(path)
    assert rows[0] == csv_files.GAMMA_COLUMNS
    assert [r[0] for r in rows[1:]] == [_expected(g.case) for g in res.gammas]
    assert [r[2] for r in rows[1:]] == [repr(g.ours) for g in res.gammas]


def test_csv_numpy_numbers_keep_their_digits(tmp_path):
    """A NumPy float in a table is written as the plain number it is."""
    np = pytest.importorskip("numpy")
    table = Table("table_9_2", "t", ["a", "b"], [{"a": np.float64(0.1), "b": np.int64(-3)}])
    path = tmp_path / "t.csv"
    csv_files.write_table(table, path)
    assert _read(path) == [["a", "b"], ["0.1", "-3"]]


@pytest.mark.parametrize("kind", ["table", "figure"])
@pytest.mark.parametrize("ident", ["../../escaped", "a/b", "x' onload='1", "", "A" * 65])
def test_ids_are_checked_before_writing(kind, ident, tmp_path):
    """A table or figure id that is not a plain name (it names a file and an anchor) is a
    FileFormatError naming it, and nothing is written."""
    res = chapter(BENIGN)
    target = res.tables[0] if kind == "table" else res.figures[0]
    target.id = ident
    out = tmp_path / "out"
    out.mkdir()
    with pytest.raises(FileFormatError, match=f"{kind}.id"):
        rep.write([res], out, 1.0, quick=True)
    assert list(out.iterdir()) == []


@pytest.mark.parametrize("v", [math.nan, math.inf, -math.inf])
def test_non_finite_values_print_as_text(v):
    """A non-finite value prints as the text 'nan' / 'inf' / '-inf' in every printed form
    (a value, a gamma, a percentage), never as a number or a signed 'nan %'."""
    from suspension.report import cells

    word = "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    assert cells.value(v) == cells.gamma(v) == cells.percent(v) == cells.cell("rel_diff", v)
    assert cells.percent(v) == word


@pytest.mark.parametrize("generator", ["contents_html", "table_html", "chapter_html"])
def test_page_ids_are_attribute_text(generator, tmp_path):
    """A table id that is not a plain name, given straight to the page's generators, stays
    inside its attribute (the page's writer refuses it before that)."""
    hostile, benign = chapter(BENIGN), chapter(BENIGN)
    hostile.tables[0].id = "x' onmouseover='alert(1)"
    make = GENERATORS[generator]
    assert elements(make(hostile, tmp_path)).tags == elements(make(benign, tmp_path)).tags


def test_figure_source_is_a_file_of_the_report():
    """A figure whose id is not a plain name has no image source: FileFormatError."""
    res = chapter(BENIGN)
    res.figures[0].id = "../../../etc/passwd"
    with pytest.raises(FileFormatError, match="figure.id"):
        page.figure_html(res.figures[0])


def test_update_docs_refuses_a_symlink(tmp_path):
    """The docs splice replaces the file atomically and writes through no symbolic link: the
    file a link points to is left as it was."""
    target = tmp_path / "elsewhere.md"
    original = f"{markdown.DOCS_BEGIN}\nold\n{markdown.DOCS_END}\n"
    target.write_text(original)
    link = tmp_path / "reproduction.md"
    link.symlink_to(target)
    with pytest.raises(FileFormatError, match="symbolic link"):
        markdown.update_docs(link, _numbers(BENIGN))
    assert target.read_text() == original and link.is_symlink()


def test_update_docs_keeps_names_inert(tmp_path):
    """Spliced into the docs, a name holding the end marker ends no section: the docs keep
    one section, and a second splice replaces all of it."""
    doc = tmp_path / "reproduction.md"
    doc.write_text(f"head\n{markdown.DOCS_BEGIN}\nold\n{markdown.DOCS_END}\ntail\n")
    res = chapter(BENIGN)
    res.gammas[0].case = res.tables[0].title = res.notes[0] = markdown.DOCS_END
    markdown.update_docs(doc, markdown.numbers_markdown([res], 1.0, True, _summary(res)))
    markdown.update_docs(doc, _numbers(BENIGN))
    text = doc.read_text()
    assert text.startswith(f"head\n{markdown.DOCS_BEGIN}\n") and text.endswith("tail\n")
    assert text.count(markdown.DOCS_END) == 1


def test_figure_names_are_drawn_literally(tmp_path):
    """A figure whose title, axis and legend labels hold mathtext ('$'), a lone '$' or a
    leading '_' is drawn (names are drawn as written, never parsed as mathtext)."""
    from suspension.report import figures

    fig = chapter(BENIGN).figures[0]
    fig.title = "$\\frac{$ " + HOSTILE[0]
    fig.panels[0].ylabel, fig.panels[0].xlabel = "cost in $", "$^$"
    fig.panels[0].series[0].label = "$\\undefinedmacro$"
    fig.panels[0].series[1].label = "_hidden"
    figures.draw_figure(fig, tmp_path / "fig_9_1.png")
    assert (tmp_path / "fig_9_1.png").stat().st_size > 0
    assert figures.plain("_hidden") == " _hidden" and figures.plain("a $ b") == "a \\$ b"
